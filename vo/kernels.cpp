#include "vo/kernels.h"

#include <cstdlib>
#include <utility>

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

uint32_t block_sum_scalar(const uint8_t* p, int stride, int w, int h) {
    uint32_t s = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            s += p[static_cast<long>(y) * stride + x];
    return s;
}

void add_offset_scalar(const uint8_t* src, int stride, int w, int h, int offset, uint8_t* dst) {
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const int v = src[static_cast<long>(y) * stride + x] + offset;
            dst[y * w + x] = static_cast<uint8_t>(v < 0 ? 0 : v > 255 ? 255 : v);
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

void sad_window_scalar(const uint8_t* tmpl, int t_stride, const uint8_t* origin, int i_stride,
                       int w, int h, int r, uint32_t* out) {
    const int side = 2 * r + 1;
    for (int dy = -r; dy <= r; ++dy)
        for (int dx = -r; dx <= r; ++dx)
            out[(dy + r) * side + (dx + r)] = sad_scalar(
                tmpl, t_stride, origin + static_cast<long>(dy) * i_stride + dx, i_stride, w, h);
}

void lk_gradients_scalar(const uint8_t* p, int stride, int m, int16_t* gx, int16_t* gy,
                         int64_t sums[6]) {
    int64_t hxx = 0, hxy = 0, hyy = 0, sgx = 0, sgy = 0, st = 0;
    for (int y = 0; y < m; ++y) {
        const uint8_t* r = p + static_cast<long>(y) * stride;
        const uint8_t* up = r - stride;
        const uint8_t* dn = r + stride;
        for (int x = 0; x < m; ++x) {
            const int ggx = r[x + 1] - r[x - 1], ggy = dn[x] - up[x];
            gx[y * m + x] = static_cast<int16_t>(ggx);
            gy[y * m + x] = static_cast<int16_t>(ggy);
            hxx += ggx * ggx;
            hxy += ggx * ggy;
            hyy += ggy * ggy;
            sgx += ggx;
            sgy += ggy;
            st += r[x];
        }
    }
    sums[0] = hxx;
    sums[1] = hxy;
    sums[2] = hyy;
    sums[3] = sgx;
    sums[4] = sgy;
    sums[5] = st;
}

// Sobel responses of columns [x0, x1) of one row (a above, b, c below).
static void sobel_row_scalar(const uint8_t* a, const uint8_t* b, const uint8_t* c, int x0, int x1,
                             int delta, int* count, int64_t sums[3]) {
    for (int x = x0; x < x1; ++x) {
        const int gx = (a[x + 1] + 2 * b[x + 1] + c[x + 1]) - (a[x - 1] + 2 * b[x - 1] + c[x - 1]);
        const int gy = (c[x - 1] + 2 * c[x] + c[x + 1]) - (a[x - 1] + 2 * a[x] + a[x + 1]);
        *count += (std::abs(gx) > delta) & (std::abs(gy) > delta);
        sums[0] += gx * gx;
        sums[1] += gy * gy;
        sums[2] += gx * gy;
    }
}

void sobel_stats_scalar(const uint8_t* p, int stride, int m, int delta, int* count,
                        int64_t sums[3]) {
    *count = 0;
    sums[0] = sums[1] = sums[2] = 0;
    for (int y = 0; y < m; ++y) {
        const uint8_t* b = p + static_cast<long>(y) * stride;
        sobel_row_scalar(b - stride, b, b + stride, 0, m, delta, count, sums);
    }
}

void lk_patch_scalar(const uint8_t* c, int c_stride, const uint8_t* t, int t_stride,
                     const int16_t* gx, const int16_t* gy, int m, int fx, int fy, int64_t out[4]) {
    out[0] = out[1] = out[2] = out[3] = 0;
    for (int y = 0; y < m; ++y) {
        const uint8_t* c0 = c + static_cast<long>(y) * c_stride;
        // Row sums in chunks of 32 pixels stay inside int32.
        for (int x = 0; x < m; x += 32) {
            const int len = m - x < 32 ? m - x : 32;
            int32_t acc[4] = {0, 0, 0, 0};
            lk_row_scalar(c0 + x, c0 + c_stride + x, t + static_cast<long>(y) * t_stride + x,
                          gx + y * m + x, gy + y * m + x, len, fx, fy, acc);
            for (int k = 0; k < 4; ++k)
                out[k] += acc[k];
        }
    }
}

#if defined(__ARM_NEON)

bool have_neon() {
    return true;
}

namespace {

// Lucas-Kanade sums of 8 pixels, into 32-bit lanes.
struct LkAcc {
    int32x4_t bx = vdupq_n_s32(0), by = vdupq_n_s32(0), abs_e = vdupq_n_s32(0);
    uint32x4_t s = vdupq_n_u32(0);
};

struct LkWeights {
    uint16x8_t wx0, wx1;
    uint16x4_t wy0, wy1;
    LkWeights(int fx, int fy)
        : wx0(vdupq_n_u16(static_cast<uint16_t>(256 - fx))),
          wx1(vdupq_n_u16(static_cast<uint16_t>(fx))),
          wy0(vdup_n_u16(static_cast<uint16_t>(256 - fy))),
          wy1(vdup_n_u16(static_cast<uint16_t>(fy))) {}
};

inline void lk_block8(const uint8_t* c0, const uint8_t* c1, const uint8_t* t, const int16_t* gx,
                      const int16_t* gy, const LkWeights& w, LkAcc& a) {
    // Horizontal pass: at most 255 * 256, exact in 16 bits.
    const uint16x8_t h0 =
        vmlaq_u16(vmulq_u16(vmovl_u8(vld1_u8(c0)), w.wx0), vmovl_u8(vld1_u8(c0 + 1)), w.wx1);
    const uint16x8_t h1 =
        vmlaq_u16(vmulq_u16(vmovl_u8(vld1_u8(c1)), w.wx0), vmovl_u8(vld1_u8(c1 + 1)), w.wx1);
    // Vertical pass in 32 bits, then (v + 128) >> 8 back to 16.
    const uint32x4_t vlo = vmlal_u16(vmull_u16(vget_low_u16(h0), w.wy0), vget_low_u16(h1), w.wy1);
    const uint32x4_t vhi = vmlal_u16(vmull_u16(vget_high_u16(h0), w.wy0), vget_high_u16(h1), w.wy1);
    const uint16x8_t s = vcombine_u16(vrshrn_n_u32(vlo, 8), vrshrn_n_u32(vhi, 8));
    const uint16x8_t tq = vshll_n_u8(vld1_u8(t), 8);
    const int32x4_t elo = vreinterpretq_s32_u32(vsubl_u16(vget_low_u16(s), vget_low_u16(tq)));
    const int32x4_t ehi = vreinterpretq_s32_u32(vsubl_u16(vget_high_u16(s), vget_high_u16(tq)));
    const int16x8_t g1 = vld1q_s16(gx), g2 = vld1q_s16(gy);
    a.bx = vmlaq_s32(a.bx, vmovl_s16(vget_low_s16(g1)), elo);
    a.bx = vmlaq_s32(a.bx, vmovl_s16(vget_high_s16(g1)), ehi);
    a.by = vmlaq_s32(a.by, vmovl_s16(vget_low_s16(g2)), elo);
    a.by = vmlaq_s32(a.by, vmovl_s16(vget_high_s16(g2)), ehi);
    a.s = vpadalq_u16(a.s, s);
    a.abs_e = vaddq_s32(a.abs_e, vaddq_s32(vabsq_s32(elo), vabsq_s32(ehi)));
}

}  // namespace

void lk_row(const uint8_t* c0, const uint8_t* c1, const uint8_t* t, const int16_t* gx,
            const int16_t* gy, int n, int fx, int fy, int32_t out[4]) {
    const LkWeights w(fx, fy);
    LkAcc a;
    int x = 0;
    for (; x + 8 <= n; x += 8)
        lk_block8(c0 + x, c1 + x, t + x, gx + x, gy + x, w, a);
    if (x < n) lk_row_scalar(c0 + x, c1 + x, t + x, gx + x, gy + x, n - x, fx, fy, out);
    out[0] += vaddvq_s32_compat(a.bx);
    out[1] += vaddvq_s32_compat(a.by);
    out[2] += static_cast<int32_t>(vaddvq_u32_compat(a.s));
    out[3] += vaddvq_s32_compat(a.abs_e);
}

void lk_patch(const uint8_t* c, int c_stride, const uint8_t* t, int t_stride, const int16_t* gx,
              const int16_t* gy, int m, int fx, int fy, int64_t out[4]) {
    // Per row, |gx e| <= 255 * 65280 summed over 2 m / 8 pixels a lane stays in
    // int32 for m <= 64; the row's lanes are then widened into 64 bits. s and
    // |e| (<= 65280 a pixel, m m / 4 pixels a lane) stay in 32 bits.
    const LkWeights w(fx, fy);
    const int m8 = m & ~7;  // (unrolling 32 columns spills registers: slower)
    int64x2_t bx = vdupq_n_s64(0), by = vdupq_n_s64(0);
    LkAcc a;
    for (int y = 0; y < m; ++y) {
        const uint8_t* c0 = c + static_cast<long>(y) * c_stride;
        const uint8_t* tr = t + static_cast<long>(y) * t_stride;
        a.bx = vdupq_n_s32(0);
        a.by = vdupq_n_s32(0);
        for (int x = 0; x < m8; x += 8)
            lk_block8(c0 + x, c0 + c_stride + x, tr + x, gx + y * m + x, gy + y * m + x, w, a);
        bx = vpadalq_s32(bx, a.bx);
        by = vpadalq_s32(by, a.by);
    }
    out[0] = vgetq_lane_s64(bx, 0) + vgetq_lane_s64(bx, 1);
    out[1] = vgetq_lane_s64(by, 0) + vgetq_lane_s64(by, 1);
    out[2] = static_cast<int64_t>(vaddvq_u32_compat(a.s));
    out[3] = static_cast<int64_t>(vaddvq_s32_compat(a.abs_e));
    if (m8 == m) return;
    for (int y = 0; y < m; ++y) {  // the columns right of the last 8-pixel block
        const uint8_t* c0 = c + static_cast<long>(y) * c_stride;
        int32_t r[4] = {0, 0, 0, 0};
        lk_row_scalar(c0 + m8, c0 + c_stride + m8, t + static_cast<long>(y) * t_stride + m8,
                      gx + y * m + m8, gy + y * m + m8, m - m8, fx, fy, r);
        for (int k = 0; k < 4; ++k)
            out[k] += r[k];
    }
}

void lk_gradients(const uint8_t* p, int stride, int m, int16_t* gx, int16_t* gy, int64_t sums[6]) {
    // gx^2 <= 260100, m m / 4 of them a lane: inside int32 for m <= 64.
    const int m8 = m & ~7;
    int32x4_t hxx = vdupq_n_s32(0), hxy = vdupq_n_s32(0), hyy = vdupq_n_s32(0);
    int32x4_t sgx = vdupq_n_s32(0), sgy = vdupq_n_s32(0);
    uint32x4_t st = vdupq_n_u32(0);
    for (int y = 0; y < m; ++y) {
        const uint8_t* r = p + static_cast<long>(y) * stride;
        const uint8_t* up = r - stride;
        const uint8_t* dn = r + stride;
        uint16x8_t row_t = vdupq_n_u16(0);
        for (int x = 0; x < m8; x += 8) {
            const int16x8_t ggx =
                vreinterpretq_s16_u16(vsubl_u8(vld1_u8(r + x + 1), vld1_u8(r + x - 1)));
            const int16x8_t ggy = vreinterpretq_s16_u16(vsubl_u8(vld1_u8(dn + x), vld1_u8(up + x)));
            vst1q_s16(gx + y * m + x, ggx);
            vst1q_s16(gy + y * m + x, ggy);
            const int16x4_t xl = vget_low_s16(ggx), xh = vget_high_s16(ggx);
            const int16x4_t yl = vget_low_s16(ggy), yh = vget_high_s16(ggy);
            hxx = vmlal_s16(vmlal_s16(hxx, xl, xl), xh, xh);
            hxy = vmlal_s16(vmlal_s16(hxy, xl, yl), xh, yh);
            hyy = vmlal_s16(vmlal_s16(hyy, yl, yl), yh, yh);
            sgx = vpadalq_s16(sgx, ggx);
            sgy = vpadalq_s16(sgy, ggy);
            row_t = vaddw_u8(row_t, vld1_u8(r + x));
        }
        st = vpadalq_u16(st, row_t);
    }
    sums[0] = vaddvq_s32_compat(hxx);
    sums[1] = vaddvq_s32_compat(hxy);
    sums[2] = vaddvq_s32_compat(hyy);
    sums[3] = vaddvq_s32_compat(sgx);
    sums[4] = vaddvq_s32_compat(sgy);
    sums[5] = vaddvq_u32_compat(st);
    if (m8 == m) return;
    // The columns right of the last 8-pixel block.
    for (int y = 0; y < m; ++y) {
        const uint8_t* r = p + static_cast<long>(y) * stride;
        for (int x = m8; x < m; ++x) {
            const int ggx = r[x + 1] - r[x - 1], ggy = r[x + stride] - r[x - stride];
            gx[y * m + x] = static_cast<int16_t>(ggx);
            gy[y * m + x] = static_cast<int16_t>(ggy);
            sums[0] += ggx * ggx;
            sums[1] += ggx * ggy;
            sums[2] += ggy * ggy;
            sums[3] += ggx;
            sums[4] += ggy;
            sums[5] += r[x];
        }
    }
}

void sobel_stats(const uint8_t* p, int stride, int m, int delta, int* count, int64_t sums[3]) {
    // |gx|, |gy| <= 1020 fit int16; a lane gathers m / 4 products (<= 1.04e6)
    // a row in int32, widened into 64 bits per row; the count's lanes get
    // m / 8 a row, m m / 8 <= 2048 in all.
    const int m8 = m & ~7;
    const int16x8_t d = vdupq_n_s16(static_cast<int16_t>(delta));
    uint16x8_t cnt = vdupq_n_u16(0);
    int64x2_t sxx = vdupq_n_s64(0), syy = vdupq_n_s64(0), sxy = vdupq_n_s64(0);
    int tail_count = 0;
    int64_t tail[3] = {0, 0, 0};
    for (int y = 0; y < m; ++y) {
        const uint8_t* b = p + static_cast<long>(y) * stride;
        const uint8_t* a = b - stride;
        const uint8_t* c = b + stride;
        int32x4_t rxx = vdupq_n_s32(0), ryy = vdupq_n_s32(0), rxy = vdupq_n_s32(0);
        for (int x = 0; x < m8; x += 8) {
            const uint8x8_t a0 = vld1_u8(a + x - 1), a1 = vld1_u8(a + x), a2 = vld1_u8(a + x + 1);
            const uint8x8_t b0 = vld1_u8(b + x - 1), b2 = vld1_u8(b + x + 1);
            const uint8x8_t c0 = vld1_u8(c + x - 1), c1 = vld1_u8(c + x), c2 = vld1_u8(c + x + 1);
            const uint16x8_t right = vaddq_u16(vaddl_u8(a2, c2), vshll_n_u8(b2, 1));
            const uint16x8_t left = vaddq_u16(vaddl_u8(a0, c0), vshll_n_u8(b0, 1));
            const uint16x8_t down = vaddq_u16(vaddl_u8(c0, c2), vshll_n_u8(c1, 1));
            const uint16x8_t up = vaddq_u16(vaddl_u8(a0, a2), vshll_n_u8(a1, 1));
            const int16x8_t gx = vreinterpretq_s16_u16(vsubq_u16(right, left));
            const int16x8_t gy = vreinterpretq_s16_u16(vsubq_u16(down, up));
            const uint16x8_t both =
                vandq_u16(vcgtq_s16(vabsq_s16(gx), d), vcgtq_s16(vabsq_s16(gy), d));
            cnt = vsubq_u16(cnt, both);  // a true lane is 0xffff = -1
            const int16x4_t xl = vget_low_s16(gx), xh = vget_high_s16(gx);
            const int16x4_t yl = vget_low_s16(gy), yh = vget_high_s16(gy);
            rxx = vmlal_s16(vmlal_s16(rxx, xl, xl), xh, xh);
            ryy = vmlal_s16(vmlal_s16(ryy, yl, yl), yh, yh);
            rxy = vmlal_s16(vmlal_s16(rxy, xl, yl), xh, yh);
        }
        sxx = vpadalq_s32(sxx, rxx);
        syy = vpadalq_s32(syy, ryy);
        sxy = vpadalq_s32(sxy, rxy);
        if (m8 < m) sobel_row_scalar(a, b, c, m8, m, delta, &tail_count, tail);
    }
    const uint64x2_t cs = vpaddlq_u32(vpaddlq_u16(cnt));
    *count = static_cast<int>(vgetq_lane_u64(cs, 0) + vgetq_lane_u64(cs, 1)) + tail_count;
    sums[0] = vgetq_lane_s64(sxx, 0) + vgetq_lane_s64(sxx, 1) + tail[0];
    sums[1] = vgetq_lane_s64(syy, 0) + vgetq_lane_s64(syy, 1) + tail[1];
    sums[2] = vgetq_lane_s64(sxy, 0) + vgetq_lane_s64(sxy, 1) + tail[2];
}

void apply_gain(uint8_t* p, const uint16_t* g, int n) {
    // vqrdmulh: (2 (p << 7) g + 2^15) >> 16 = (p g + 128) >> 8 exactly, in
    // 16 bits (p << 7 <= 32640, g <= 32767); vqmovun saturates to 255.
    int i = 0;
    for (; i + 16 <= n; i += 16) {
        const uint8x16_t px = vld1q_u8(p + i);
        const int16x8_t lo = vreinterpretq_s16_u16(vshll_n_u8(vget_low_u8(px), 7));
        const int16x8_t hi = vreinterpretq_s16_u16(vshll_n_u8(vget_high_u8(px), 7));
        const int16x8_t g0 = vreinterpretq_s16_u16(vld1q_u16(g + i));
        const int16x8_t g1 = vreinterpretq_s16_u16(vld1q_u16(g + i + 8));
        vst1q_u8(p + i, vcombine_u8(vqmovun_s16(vqrdmulhq_s16(lo, g0)),
                                    vqmovun_s16(vqrdmulhq_s16(hi, g1))));
    }
    if (i < n) apply_gain_scalar(p + i, g + i, n - i);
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
    const int w8 = w & ~7;
    const uint32_t tail = w8 < w ? sad_scalar(a + w8, a_stride, b + w8, b_stride, w - w8, h) : 0;
    return static_cast<uint32_t>(vgetq_lane_u64(s, 0) + vgetq_lane_u64(s, 1)) + tail;
}

namespace {

// The 16 bytes at offset K of the 32 bytes (a, b): a itself for K = 0.
template <int K>
inline uint8x16_t shifted(uint8x16_t a, uint8x16_t b) {
    if constexpr (K == 0)
        return a;
    else
        return vextq_u8(a, b, K);
}
template <int K>
inline uint8x8_t shifted8(uint8x8_t a, uint8x8_t b) {
    if constexpr (K == 0)
        return a;
    else
        return vext_u8(a, b, K);
}

template <size_t... K>
inline void sad16_offsets(uint16x8_t* acc, uint8x16_t t, uint8x16_t a, uint8x16_t b,
                          std::index_sequence<K...>) {
    ((acc[K] = vabal_u8(vabal_u8(acc[K], vget_low_u8(t), vget_low_u8(shifted<K>(a, b))),
                        vget_high_u8(t), vget_high_u8(shifted<K>(a, b)))),
     ...);
}
template <size_t... K>
inline void sad8_offsets(uint16x8_t* acc, uint8x8_t t, uint8x8_t a, uint8x8_t b,
                         std::index_sequence<K...>) {
    ((acc[K] = vabal_u8(acc[K], t, shifted8<K>(a, b))), ...);
}
// The same with the lanes outside `mask` left out (a row's last columns).
template <size_t... K>
inline void sad8_masked_offsets(uint16x8_t* acc, uint8x8_t t, uint8x8_t a, uint8x8_t b,
                                uint8x8_t mask, std::index_sequence<K...>) {
    ((acc[K] = vaddw_u8(acc[K], vand_u8(vabd_u8(t, shifted8<K>(a, b)), mask))), ...);
}

// The image bytes of an 8-column block at ir for N offsets: a = [0, 8),
// b = [8, 8 + N - 1) in its first lanes, loaded without a byte past N + 7.
template <int N>
inline void image8(const uint8_t* ir, uint8x8_t& a, uint8x8_t& b) {
    a = vld1_u8(ir);
    b = a;
    if constexpr (N > 1) {
        const uint8x8_t far = vld1_u8(ir + N - 1);
        b = vext_u8(far, far, 9 - N);  // lane 0 = byte 8
    }
}

// Adds to out[k] the SAD of the w x h template against the block at
// img + k, for the N offsets k = 0..N-1 (N <= 8), from one pass over the
// template: per row the image bytes [0, w + N - 1) come in as 16-byte loads
// at x and at x + N - 1 (never past the last byte needed), and the offsets
// are byte extractions of them; a width that is not a multiple of 8 ends
// with the row's last 8 columns, the ones already counted masked out. 16
// rows at most per pass keep every 16-bit lane below 16 * 9 * 255 for
// w <= 64.
template <int N>
void sad_offsets(const uint8_t* t, int ts, const uint8_t* img, int is, int w, int h,
                 uint32_t* out) {
    const int w16 = w & ~15, w8 = w & ~7;
    // Lanes 8 - (w - w8) .. 7 of the last 8 columns are the new ones.
    static const uint8_t kMasks[8][8] = {{0, 0, 0, 0, 0, 0, 0, 0},
                                         {0, 0, 0, 0, 0, 0, 0, 255},
                                         {0, 0, 0, 0, 0, 0, 255, 255},
                                         {0, 0, 0, 0, 0, 255, 255, 255},
                                         {0, 0, 0, 0, 255, 255, 255, 255},
                                         {0, 0, 0, 255, 255, 255, 255, 255},
                                         {0, 0, 255, 255, 255, 255, 255, 255},
                                         {0, 255, 255, 255, 255, 255, 255, 255}};
    const uint8x8_t tail_mask = vld1_u8(kMasks[w - w8]);
    for (int y0 = 0; y0 < h; y0 += 16) {
        const int y1 = y0 + 16 < h ? y0 + 16 : h;
        uint16x8_t acc[N];
        for (int k = 0; k < N; ++k)
            acc[k] = vdupq_n_u16(0);
        for (int y = y0; y < y1; ++y) {
            const uint8_t* tr = t + static_cast<long>(y) * ts;
            const uint8_t* ir = img + static_cast<long>(y) * is;
            int x = 0;
            for (; x < w16; x += 16) {
                const uint8x16_t a = vld1q_u8(ir + x);
                uint8x16_t b = a;
                if constexpr (N > 1) {
                    const uint8x16_t far = vld1q_u8(ir + x + N - 1);
                    b = vextq_u8(far, far, 17 - N);  // lane 0 = byte x + 16
                }
                sad16_offsets(acc, vld1q_u8(tr + x), a, b, std::make_index_sequence<N>{});
            }
            if (x < w8) {
                uint8x8_t a, b;
                image8<N>(ir + x, a, b);
                sad8_offsets(acc, vld1_u8(tr + x), a, b, std::make_index_sequence<N>{});
            }
            if (w8 < w && w >= 8) {
                // The last w - w8 columns: the 8 columns ending at w (never
                // a byte past the row), the ones already counted masked out.
                const int xe = w - 8;
                uint8x8_t ae, be;
                image8<N>(ir + xe, ae, be);
                sad8_masked_offsets(acc, vld1_u8(tr + xe), ae, be, tail_mask,
                                    std::make_index_sequence<N>{});
            }
        }
        for (int k = 0; k < N; ++k) {
            const uint64x2_t s = vpaddlq_u32(vpaddlq_u16(acc[k]));
            out[k] += static_cast<uint32_t>(vgetq_lane_u64(s, 0) + vgetq_lane_u64(s, 1));
        }
    }
    if (w8 < w && w < 8)
        for (int k = 0; k < N; ++k)
            out[k] += sad_scalar(t + w8, ts, img + k + w8, is, w - w8, h);
}

// The same for a template exactly W = 12, 16, 24 or 32 wide, known at
// compile time: the row unrolls, and the accumulators stay in registers.
template <int N, int W>
__attribute__((always_inline)) inline void sad_offsets_fixed(const uint8_t* t, int ts,
                                                             const uint8_t* img, int is, int h,
                                                             uint32_t* out) {
    static_assert(W % 8 == 0 || W % 8 == 4, "16-byte blocks, then an 8- or a masked 4-column one");
    constexpr int W16 = W & ~15;
    const uint8x8_t mask4 = vcreate_u8(0xffffffff00000000ull);  // lanes 4..7
    for (int y0 = 0; y0 < h; y0 += 16) {
        const int y1 = y0 + 16 < h ? y0 + 16 : h;
        uint16x8_t acc[N];
        for (int k = 0; k < N; ++k)
            acc[k] = vdupq_n_u16(0);
        const uint8_t* tr = t + static_cast<long>(y0) * ts;
        const uint8_t* ir = img + static_cast<long>(y0) * is;
        for (int y = y0; y < y1; ++y, tr += ts, ir += is) {
            for (int x = 0; x < W16; x += 16) {
                const uint8x16_t a = vld1q_u8(ir + x);
                uint8x16_t b = a;
                if constexpr (N > 1) {
                    const uint8x16_t far = vld1q_u8(ir + x + N - 1);
                    b = vextq_u8(far, far, 17 - N);
                }
                sad16_offsets(acc, vld1q_u8(tr + x), a, b, std::make_index_sequence<N>{});
            }
            if constexpr (W - W16 >= 8) {
                uint8x8_t a, b;
                image8<N>(ir + W16, a, b);
                sad8_offsets(acc, vld1_u8(tr + W16), a, b, std::make_index_sequence<N>{});
            }
            if constexpr (W % 8 == 4) {
                // The last 4 columns: the 8 ending at W, the first 4 masked.
                constexpr int xe = W - 8;
                uint8x8_t a, b;
                image8<N>(ir + xe, a, b);
                sad8_masked_offsets(acc, vld1_u8(tr + xe), a, b, mask4,
                                    std::make_index_sequence<N>{});
            }
        }
        for (int k = 0; k < N; ++k) {
            const uint64x2_t s = vpaddlq_u32(vpaddlq_u16(acc[k]));
            out[k] += static_cast<uint32_t>(vgetq_lane_u64(s, 0) + vgetq_lane_u64(s, 1));
        }
    }
}

template <int N>
void sad_offsets_w(const uint8_t* t, int ts, const uint8_t* img, int is, int w, int h,
                   uint32_t* out) {
    if (w == 12) return sad_offsets_fixed<N, 12>(t, ts, img, is, h, out);
    if (w == 16) return sad_offsets_fixed<N, 16>(t, ts, img, is, h, out);
    if (w == 24) return sad_offsets_fixed<N, 24>(t, ts, img, is, h, out);
    if (w == 32) return sad_offsets_fixed<N, 32>(t, ts, img, is, h, out);
    sad_offsets<N>(t, ts, img, is, w, h, out);
}

void sad_offsets_n(int n, const uint8_t* t, int ts, const uint8_t* img, int is, int w, int h,
                   uint32_t* out) {
    switch (n) {
        case 1:
            return sad_offsets_w<1>(t, ts, img, is, w, h, out);
        case 2:
            return sad_offsets_w<2>(t, ts, img, is, w, h, out);
        case 3:
            return sad_offsets_w<3>(t, ts, img, is, w, h, out);
        case 4:
            return sad_offsets_w<4>(t, ts, img, is, w, h, out);
        case 5:
            return sad_offsets_w<5>(t, ts, img, is, w, h, out);
        case 6:
            return sad_offsets_w<6>(t, ts, img, is, w, h, out);
        case 7:
            return sad_offsets_w<7>(t, ts, img, is, w, h, out);
        default:
            return sad_offsets_w<8>(t, ts, img, is, w, h, out);
    }
}

}  // namespace

void sad_window(const uint8_t* tmpl, int t_stride, const uint8_t* origin, int i_stride, int w,
                int h, int r, uint32_t* out) {
    const int side = 2 * r + 1;
    for (int i = 0; i < side * side; ++i)
        out[i] = 0;
    for (int dy = -r; dy <= r; ++dy) {
        const uint8_t* row = origin + static_cast<long>(dy) * i_stride;
        uint32_t* o = out + (dy + r) * side;
        for (int dx = -r; dx <= r; dx += 8) {
            const int n = r - dx + 1 < 8 ? r - dx + 1 : 8;
            sad_offsets_n(n, tmpl, t_stride, row + dx, i_stride, w, h, o + dx + r);
        }
    }
}

uint32_t block_sum(const uint8_t* p, int stride, int w, int h) {
    // A u16 lane gathers two pixels per 16 of a row (at most 2 * 255 * 16
    // at w = 256); each row is folded into 32 bits before the next.
    uint32x4_t total = vdupq_n_u32(0);
    uint32_t tail = 0;
    const int w16 = w & ~15, w8 = w & ~7;
    for (int y = 0; y < h; ++y) {
        const uint8_t* r = p + static_cast<long>(y) * stride;
        uint16x8_t acc = vdupq_n_u16(0);
        for (int x = 0; x < w16; x += 16)
            acc = vpadalq_u8(acc, vld1q_u8(r + x));
        if (w16 < w8) acc = vpadalq_u8(acc, vcombine_u8(vld1_u8(r + w16), vdup_n_u8(0)));
        total = vpadalq_u16(total, acc);
        for (int x = w8; x < w; ++x)
            tail += r[x];
    }
    return vaddvq_u32_compat(total) + tail;
}

void add_offset(const uint8_t* src, int stride, int w, int h, int offset, uint8_t* dst) {
    const int w16 = w & ~15;
    const uint8x16_t up = vdupq_n_u8(static_cast<uint8_t>(offset > 255 ? 255
                                                          : offset > 0 ? offset
                                                                       : 0));
    const uint8x16_t down = vdupq_n_u8(static_cast<uint8_t>(offset < -255 ? 255
                                                            : offset < 0  ? -offset
                                                                          : 0));
    for (int y = 0; y < h; ++y) {
        const uint8_t* r = src + static_cast<long>(y) * stride;
        uint8_t* d = dst + y * w;
        for (int x = 0; x < w16; x += 16)
            vst1q_u8(d + x, vqsubq_u8(vqaddq_u8(vld1q_u8(r + x), up), down));
        if (w16 < w) add_offset_scalar(r + w16, stride, w - w16, 1, offset, d + w16);
    }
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

uint32_t block_sum(const uint8_t* p, int stride, int w, int h) {
    return block_sum_scalar(p, stride, w, h);
}

void add_offset(const uint8_t* src, int stride, int w, int h, int offset, uint8_t* dst) {
    add_offset_scalar(src, stride, w, h, offset, dst);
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

void sad_window(const uint8_t* tmpl, int t_stride, const uint8_t* origin, int i_stride, int w,
                int h, int r, uint32_t* out) {
    sad_window_scalar(tmpl, t_stride, origin, i_stride, w, h, r, out);
}

void lk_gradients(const uint8_t* p, int stride, int m, int16_t* gx, int16_t* gy, int64_t sums[6]) {
    lk_gradients_scalar(p, stride, m, gx, gy, sums);
}

void sobel_stats(const uint8_t* p, int stride, int m, int delta, int* count, int64_t sums[3]) {
    sobel_stats_scalar(p, stride, m, delta, count, sums);
}

void lk_patch(const uint8_t* c, int c_stride, const uint8_t* t, int t_stride, const int16_t* gx,
              const int16_t* gy, int m, int fx, int fy, int64_t out[4]) {
    lk_patch_scalar(c, c_stride, t, t_stride, gx, gy, m, fx, fy, out);
}

#endif

}  // namespace suelo::vo
