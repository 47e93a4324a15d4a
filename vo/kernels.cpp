#include "vo/kernels.h"

#include <cstdlib>

#if defined(__ARM_NEON)
#include <arm_neon.h>

namespace {
// ARMv7 has no across-vector add; fold pairwise.
inline int32_t vaddvq_s32_compat(int32x4_t v) {
    const int32x2_t p = vadd_s32(vget_low_s32(v), vget_high_s32(v));
    return vget_lane_s32(vpadd_s32(p, p), 0);
}
inline uint32_t vaddvq_u32_compat(uint32x4_t v) {
    const uint32x2_t p = vadd_u32(vget_low_u32(v), vget_high_u32(v));
    return vget_lane_u32(vpadd_u32(p, p), 0);
}
}  // namespace
#endif

namespace suelo::vo {

uint32_t sad_scalar(const uint8_t* a, int a_stride, const uint8_t* b, int b_stride, int w, int h) {
    uint32_t sum = 0;
    for (int y = 0; y < h; ++y) {
        const uint8_t* ra = a + static_cast<long>(y) * a_stride;
        const uint8_t* rb = b + static_cast<long>(y) * b_stride;
        for (int x = 0; x < w; ++x)
            sum += static_cast<uint32_t>(std::abs(ra[x] - rb[x]));
    }
    return sum;
}

// 2x2 box filter over one output row, from column x on (scalar).
static void downsample_row(const uint8_t* r0, const uint8_t* r1, uint8_t* d, int x, int w) {
    for (; x < w; ++x)
        d[x] =
            static_cast<uint8_t>((r0[2 * x] + r0[2 * x + 1] + r1[2 * x] + r1[2 * x + 1] + 2) >> 2);
}

void downsample2_scalar(const ImageView& src, uint8_t* dst, int dst_stride) {
    const int w = src.width / 2, h = src.height / 2;
    for (int y = 0; y < h; ++y)
        downsample_row(src.row(2 * y), src.row(2 * y + 1), dst + static_cast<long>(y) * dst_stride,
                       0, w);
}

void apply_gain_scalar(uint8_t* p, const uint16_t* g, int n) {
    for (int i = 0; i < n; ++i) {
        const uint32_t v = (static_cast<uint32_t>(p[i]) * g[i] + 128) >> 8;
        p[i] = static_cast<uint8_t>(v > 255 ? 255 : v);
    }
}

void lk_row_scalar(const uint8_t* c0, const uint8_t* c1, const uint8_t* t, const int16_t* gx,
                   const int16_t* gy, int n, int fx, int fy, int32_t out[4]) {
    int32_t bx = 0, by = 0, ss = 0, sa = 0;
    for (int x = 0; x < n; ++x) {
        const int h0 = c0[x] * (256 - fx) + c0[x + 1] * fx;
        const int h1 = c1[x] * (256 - fx) + c1[x + 1] * fx;
        const int s = (h0 * (256 - fy) + h1 * fy + 128) >> 8;
        const int e = s - (t[x] << 8);
        bx += gx[x] * e;
        by += gy[x] * e;
        ss += s;
        sa += e < 0 ? -e : e;
    }
    out[0] += bx;
    out[1] += by;
    out[2] += ss;
    out[3] += sa;
}

#if defined(__ARM_NEON)

bool have_neon() {
    return true;
}

void lk_row(const uint8_t* c0, const uint8_t* c1, const uint8_t* t, const int16_t* gx,
            const int16_t* gy, int n, int fx, int fy, int32_t out[4]) {
    const uint16x8_t wx0 = vdupq_n_u16(static_cast<uint16_t>(256 - fx));
    const uint16x8_t wx1 = vdupq_n_u16(static_cast<uint16_t>(fx));
    const uint16x4_t wy0 = vdup_n_u16(static_cast<uint16_t>(256 - fy));
    const uint16x4_t wy1 = vdup_n_u16(static_cast<uint16_t>(fy));
    int32x4_t abx = vdupq_n_s32(0), aby = vdupq_n_s32(0), aa = vdupq_n_s32(0);
    uint32x4_t as = vdupq_n_u32(0);
    int x = 0;
    for (; x + 8 <= n; x += 8) {
        // Horizontal pass: at most 255 * 256, exact in 16 bits.
        const uint16x8_t h0 = vmlaq_u16(vmulq_u16(vmovl_u8(vld1_u8(c0 + x)), wx0),
                                        vmovl_u8(vld1_u8(c0 + x + 1)), wx1);
        const uint16x8_t h1 = vmlaq_u16(vmulq_u16(vmovl_u8(vld1_u8(c1 + x)), wx0),
                                        vmovl_u8(vld1_u8(c1 + x + 1)), wx1);
        // Vertical pass in 32 bits, then (v + 128) >> 8 back to 16.
        const uint32x4_t vlo = vmlal_u16(vmull_u16(vget_low_u16(h0), wy0), vget_low_u16(h1), wy1);
        const uint32x4_t vhi = vmlal_u16(vmull_u16(vget_high_u16(h0), wy0), vget_high_u16(h1), wy1);
        const uint16x8_t s = vcombine_u16(vrshrn_n_u32(vlo, 8), vrshrn_n_u32(vhi, 8));
        const uint16x8_t tq = vshll_n_u8(vld1_u8(t + x), 8);
        const int32x4_t elo = vreinterpretq_s32_u32(vsubl_u16(vget_low_u16(s), vget_low_u16(tq)));
        const int32x4_t ehi = vreinterpretq_s32_u32(vsubl_u16(vget_high_u16(s), vget_high_u16(tq)));
        const int16x8_t g1 = vld1q_s16(gx + x), g2 = vld1q_s16(gy + x);
        abx = vmlaq_s32(abx, vmovl_s16(vget_low_s16(g1)), elo);
        abx = vmlaq_s32(abx, vmovl_s16(vget_high_s16(g1)), ehi);
        aby = vmlaq_s32(aby, vmovl_s16(vget_low_s16(g2)), elo);
        aby = vmlaq_s32(aby, vmovl_s16(vget_high_s16(g2)), ehi);
        as = vpadalq_u16(as, s);
        aa = vaddq_s32(aa, vaddq_s32(vabsq_s32(elo), vabsq_s32(ehi)));
    }
    int32_t tail[4] = {0, 0, 0, 0};
    lk_row_scalar(c0 + x, c1 + x, t + x, gx + x, gy + x, n - x, fx, fy, tail);
    out[0] += vaddvq_s32_compat(abx) + tail[0];
    out[1] += vaddvq_s32_compat(aby) + tail[1];
    out[2] += static_cast<int32_t>(vaddvq_u32_compat(as)) + tail[2];
    out[3] += vaddvq_s32_compat(aa) + tail[3];
}

void apply_gain(uint8_t* p, const uint16_t* g, int n) {
    int i = 0;
    for (; i + 8 <= n; i += 8) {
        const uint16x8_t px = vmovl_u8(vld1_u8(p + i));
        const uint16x8_t gn = vld1q_u16(g + i);
        const uint32x4_t lo = vmull_u16(vget_low_u16(px), vget_low_u16(gn));
        const uint32x4_t hi = vmull_u16(vget_high_u16(px), vget_high_u16(gn));
        // (v + 128) >> 8, saturating to 16 and then 8 bits.
        const uint16x8_t v = vcombine_u16(vqrshrn_n_u32(lo, 8), vqrshrn_n_u32(hi, 8));
        vst1_u8(p + i, vqmovn_u16(v));
    }
    apply_gain_scalar(p + i, g + i, n - i);
}

uint32_t sad(const uint8_t* a, int a_stride, const uint8_t* b, int b_stride, int w, int h) {
    // 16-bit lane accumulators: a lane gathers w / 8 differences of at most
    // 255 per row, so 16 rows of a 64-wide block reach 16 * 8 * 255 = 32640;
    // the lanes are folded into 32 bits every 16 rows, before any overflow.
    uint32x4_t total = vdupq_n_u32(0);
    for (int y0 = 0; y0 < h; y0 += 16) {
        const int y1 = y0 + 16 < h ? y0 + 16 : h;
        uint16x8_t acc = vdupq_n_u16(0);
        for (int y = y0; y < y1; ++y) {
            const uint8_t* ra = a + static_cast<long>(y) * a_stride;
            const uint8_t* rb = b + static_cast<long>(y) * b_stride;
            int x = 0;
            for (; x + 16 <= w; x += 16) {
                const uint8x16_t va = vld1q_u8(ra + x);
                const uint8x16_t vb = vld1q_u8(rb + x);
                acc = vabal_u8(acc, vget_low_u8(va), vget_low_u8(vb));
                acc = vabal_u8(acc, vget_high_u8(va), vget_high_u8(vb));
            }
            for (; x + 8 <= w; x += 8)
                acc = vabal_u8(acc, vld1_u8(ra + x), vld1_u8(rb + x));
        }
        total = vpadalq_u16(total, acc);
    }
    uint64x2_t s = vpaddlq_u32(total);
    return static_cast<uint32_t>(vgetq_lane_u64(s, 0) + vgetq_lane_u64(s, 1));
}

void downsample2(const ImageView& src, uint8_t* dst, int dst_stride) {
    const int w = src.width / 2, h = src.height / 2;
    for (int y = 0; y < h; ++y) {
        const uint8_t* r0 = src.row(2 * y);
        const uint8_t* r1 = src.row(2 * y + 1);
        uint8_t* d = dst + static_cast<long>(y) * dst_stride;
        int x = 0;
        for (; x + 8 <= w; x += 8) {
            const uint8x16_t a = vld1q_u8(r0 + 2 * x);
            const uint8x16_t b = vld1q_u8(r1 + 2 * x);
            // Pairwise sums of each row, then of both rows: 16-bit, exact.
            const uint16x8_t s = vaddq_u16(vpaddlq_u8(a), vpaddlq_u8(b));
            vst1_u8(d + x, vrshrn_n_u16(s, 2));  // (s + 2) >> 2
        }
        downsample_row(r0, r1, d, x, w);
    }
}

#else

bool have_neon() {
    return false;
}

void apply_gain(uint8_t* p, const uint16_t* g, int n) {
    apply_gain_scalar(p, g, n);
}

void lk_row(const uint8_t* c0, const uint8_t* c1, const uint8_t* t, const int16_t* gx,
            const int16_t* gy, int n, int fx, int fy, int32_t out[4]) {
    lk_row_scalar(c0, c1, t, gx, gy, n, fx, fy, out);
}

uint32_t sad(const uint8_t* a, int a_stride, const uint8_t* b, int b_stride, int w, int h) {
    return sad_scalar(a, a_stride, b, b_stride, w, h);
}

void downsample2(const ImageView& src, uint8_t* dst, int dst_stride) {
    downsample2_scalar(src, dst, dst_stride);
}

#endif

void sad_window(const uint8_t* tmpl, int t_stride, const uint8_t* origin, int i_stride, int w,
                int h, int r, uint32_t* out) {
    const int side = 2 * r + 1;
    for (int dy = -r; dy <= r; ++dy) {
        for (int dx = -r; dx <= r; ++dx) {
            out[(dy + r) * side + (dx + r)] =
                sad(tmpl, t_stride, origin + static_cast<long>(dy) * i_stride + dx, i_stride, w, h);
        }
    }
}

}  // namespace suelo::vo
