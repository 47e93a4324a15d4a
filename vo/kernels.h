// The aligner's inner loops, in fixed point. Each kernel has a portable
// scalar reference (`*_scalar`) and, on ARM, a NEON version; the dispatching
// name picks NEON where it was compiled in. Both must agree bit for bit
// (tests/test_vo_kernels.cpp, run natively and under qemu-arm-static).
#pragma once

#include <cstdint>

#include "vo/image.h"

namespace suelo::vo {

// Sum of absolute differences of a w x h block (w <= 64).
uint32_t sad_scalar(const uint8_t* a, int a_stride, const uint8_t* b, int b_stride, int w, int h);
uint32_t sad(const uint8_t* a, int a_stride, const uint8_t* b, int b_stride, int w, int h);

// SAD of one template against every offset of a (2r+1) x (2r+1) window:
// out[(dy + r) * (2r + 1) + (dx + r)] = SAD(template, image at origin + (dx, dy)).
// The caller guarantees the whole window lies inside the image; w <= 64.
// NEON computes up to eight horizontal offsets per pass over the template.
void sad_window_scalar(const uint8_t* tmpl, int t_stride, const uint8_t* origin, int i_stride,
                       int w, int h, int r, uint32_t* out);
void sad_window(const uint8_t* tmpl, int t_stride, const uint8_t* origin, int i_stride, int w,
                int h, int r, uint32_t* out);

// 2x2 box downsample: dst is (src.width / 2) x (src.height / 2), rounded
// to nearest ((a + b + c + d + 2) >> 2).
void downsample2_scalar(const ImageView& src, uint8_t* dst, int dst_stride);
void downsample2(const ImageView& src, uint8_t* dst, int dst_stride);

// Per-pixel gain in Q8 (256 = 1.0, at most 32767): out = min(255, (p * g +
// 128) >> 8), in place over n pixels. Flat-field / vignetting correction.
void apply_gain_scalar(uint8_t* pixels, const uint16_t* gain_q8, int n);
void apply_gain(uint8_t* pixels, const uint16_t* gain_q8, int n);

// One row of the Lucas-Kanade sums: bilinear sample of the current image at
// a Q8 sub-pixel offset (fx, fy in 0..255) from rows c0/c1, in Q8 intensity
// s = ((c0[x](256-fx) + c0[x+1]fx)(256-fy) + (c1[x](256-fx) + c1[x+1]fx)fy
//      + 128) >> 8,
// error e = s - 256 t[x], and out += {sum gx e, sum gy e, sum s, sum |e|}.
// n <= 32 keeps every sum inside int32.
void lk_row_scalar(const uint8_t* c0, const uint8_t* c1, const uint8_t* t, const int16_t* gx,
                   const int16_t* gy, int n, int fx, int fy, int32_t out[4]);
void lk_row(const uint8_t* c0, const uint8_t* c1, const uint8_t* t, const int16_t* gx,
            const int16_t* gy, int n, int fx, int fy, int32_t out[4]);

// The template side of inverse-compositional Lucas-Kanade on an m x m patch
// at p (1-pixel border readable): central-difference gradients (x2),
// gx[y m + x] = p[y][x+1] - p[y][x-1], gy = p[y+1][x] - p[y-1][x], and
// sums = {sum gx^2, sum gx gy, sum gy^2, sum gx, sum gy, sum p} (m <= 64).
void lk_gradients_scalar(const uint8_t* p, int stride, int m, int16_t* gx, int16_t* gy,
                         int64_t sums[6]);
void lk_gradients(const uint8_t* p, int stride, int m, int16_t* gx, int16_t* gy, int64_t sums[6]);

// One Lucas-Kanade iteration's sums over the whole m x m patch: lk_row() for
// every row r (c0 = c + r c_stride, c1 = c0 + c_stride, t + r t_stride,
// gx/gy + r m), exact in 64 bits: out = {sum gx e, sum gy e, sum s, sum |e|}.
void lk_patch_scalar(const uint8_t* c, int c_stride, const uint8_t* t, int t_stride,
                     const int16_t* gx, const int16_t* gy, int m, int fx, int fy, int64_t out[4]);
void lk_patch(const uint8_t* c, int c_stride, const uint8_t* t, int t_stride, const int16_t* gx,
              const int16_t* gy, int m, int fx, int fy, int64_t out[4]);

// The selection's Sobel statistics of the m x m patch at p (1-pixel border
// readable): gx = Eq. 5.7, gy = Eq. 5.6 (3x3 Sobel); count = pixels with
// |gx| > delta and |gy| > delta (Eqs. 5.12-5.15), sums = {sum gx^2,
// sum gy^2, sum gx gy} (m <= 128, 0 <= delta <= 32767).
void sobel_stats_scalar(const uint8_t* p, int stride, int m, int delta, int* count,
                        int64_t sums[3]);
void sobel_stats(const uint8_t* p, int stride, int m, int delta, int* count, int64_t sums[3]);

// Sum of the pixels of a w x h block (w, h <= 256: the sum fits 32 bits).
uint32_t block_sum_scalar(const uint8_t* p, int stride, int w, int h);
uint32_t block_sum(const uint8_t* p, int stride, int w, int h);

// dst = clamp(src + offset, 0, 255) over a w x h block (dst stride w): a
// template shifted by the brightness difference between two frames.
void add_offset_scalar(const uint8_t* src, int stride, int w, int h, int offset, uint8_t* dst);
void add_offset(const uint8_t* src, int stride, int w, int h, int offset, uint8_t* dst);

// True when the NEON versions are compiled in.
bool have_neon();

}  // namespace suelo::vo
