// Fixed-point kernels: the dispatching versions (NEON on ARM) must equal the
// scalar references bit for bit. On x86 both names run the scalar code, so
// that half is meaningful under qemu-arm-static, where make test-arm runs
// it; the newer kernels are also checked against a naive formula written out
// in the test, which holds the scalar references to account on every host.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

#include "tests/support/cmocka.h"
#include "vo/kernels.h"

using namespace suelo::vo;

// Naive SAD, written out independently of the kernels.
static uint32_t naive_sad(const uint8_t* a, int as, const uint8_t* b, int bs, int w, int h) {
    uint32_t s = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const int d = a[y * as + x] - b[y * bs + x];
            s += static_cast<uint32_t>(d < 0 ? -d : d);
        }
    return s;
}

static void test_sad_matches_scalar(void**) {
    std::mt19937 rng(42);
    std::vector<uint8_t> a(200 * 200), b(200 * 200);
    for (auto& p : a)
        p = static_cast<uint8_t>(rng());
    for (auto& p : b)
        p = static_cast<uint8_t>(rng());
    // Extremes too: all 0 against all 255 maximizes every lane.
    std::vector<uint8_t> zeros(200 * 200, 0), full(200 * 200, 255);
    int cases = 0;
    for (int w = 8; w <= 64; w += 8) {
        for (int h : {1, 7, 16, 17, 32, 64}) {
            for (int off = 0; off < 3; ++off) {
                const uint8_t* pa = a.data() + off * 201 + 3;
                const uint8_t* pb = b.data() + off * 199 + 5;
                const uint32_t want = naive_sad(pa, 200, pb, 200, w, h);
                assert_int_equal(sad_scalar(pa, 200, pb, 200, w, h), want);
                assert_int_equal(sad(pa, 200, pb, 200, w, h), want);
                ++cases;
            }
            assert_int_equal(sad(zeros.data(), 200, full.data(), 200, w, h),
                             static_cast<uint32_t>(255 * w * h));
        }
    }
    std::printf("# sad: %s path checked on %d cases\n", have_neon() ? "NEON" : "scalar", cases);
}

static void test_sad_window_matches_brute_force(void**) {
    std::mt19937 rng(7);
    std::vector<uint8_t> img(128 * 128), tmpl(32 * 32);
    for (auto& p : img)
        p = static_cast<uint8_t>(rng());
    for (auto& p : tmpl)
        p = static_cast<uint8_t>(rng());
    const int r = 5;
    std::vector<uint32_t> out((2 * r + 1) * (2 * r + 1));
    const uint8_t* origin = img.data() + 40 * 128 + 40;
    sad_window(tmpl.data(), 32, origin, 128, 32, 32, r, out.data());
    for (int dy = -r; dy <= r; ++dy)
        for (int dx = -r; dx <= r; ++dx)
            assert_int_equal(out[(dy + r) * (2 * r + 1) + dx + r],
                             sad_scalar(tmpl.data(), 32, origin + dy * 128 + dx, 128, 32, 32));
}

static void test_sad_odd_widths(void**) {
    // Patch sizes need not be multiples of 8 (vo.patch_size 8..128, half of it
    // on the coarse level): the columns past the last 8-pixel block count too.
    std::mt19937 rng(5);
    std::vector<uint8_t> a(100 * 100), b(100 * 100);
    for (auto& p : a)
        p = static_cast<uint8_t>(rng());
    for (auto& p : b)
        p = static_cast<uint8_t>(rng());
    for (int w : {1, 5, 9, 12, 17, 20, 33, 47, 63})
        assert_int_equal(sad(a.data() + 3, 100, b.data() + 1, 100, w, 11),
                         naive_sad(a.data() + 3, 100, b.data() + 1, 100, w, 11));
}

static void test_sad_window_matches_scalar(void**) {
    // Every radius the tracker uses (and more), widths with and without an
    // 8- or 16-column remainder, heights past one 16-row accumulator band,
    // and the extremes that fill every 16-bit lane.
    std::mt19937 rng(11);
    const int stride = 160;
    std::vector<uint8_t> img(stride * 160), tmpl(64 * 64), zeros(stride * 160, 0),
        full(64 * 64, 255);
    for (auto& p : img)
        p = static_cast<uint8_t>(rng());
    for (auto& p : tmpl)
        p = static_cast<uint8_t>(rng());
    int cases = 0;
    for (int r : {0, 1, 2, 3, 5, 7, 8, 16}) {
        for (int w : {8, 12, 16, 24, 31, 32, 40, 64}) {
            for (int h : {1, 16, 17, 32, 64}) {
                const int side = 2 * r + 1;
                std::vector<uint32_t> a(side * side), b(side * side);
                const uint8_t* origin = img.data() + 20 * stride + 20;
                sad_window(tmpl.data(), 64, origin, stride, w, h, r, a.data());
                sad_window_scalar(tmpl.data(), 64, origin, stride, w, h, r, b.data());
                for (int i = 0; i < side * side; ++i) {
                    assert_int_equal(a[i], b[i]);
                    const int dx = i % side - r, dy = i / side - r;
                    assert_int_equal(
                        b[i], naive_sad(tmpl.data(), 64, origin + dy * stride + dx, stride, w, h));
                }
                sad_window(full.data(), 64, zeros.data() + 20 * stride + 20, stride, w, h, r,
                           a.data());
                for (int i = 0; i < side * side; ++i)
                    assert_int_equal(a[i], static_cast<uint32_t>(255 * w * h));
                ++cases;
            }
        }
    }
    assert_int_equal(cases, 8 * 8 * 5);
}

static void test_sad_window_reads_only_the_window(void**) {
    // The window flush against the end of the buffer: the kernel must not
    // load a byte past it (ASan sees the heap buffer's end).
    // Widths that are not a multiple of 8 end on the row's last 8 columns.
    for (int w : {12, 16, 20, 24})
        for (int r : {1, 2, 3, 7}) {
            const int side = 2 * r + 1, stride = w + 2 * r;
            std::vector<uint8_t> img(static_cast<size_t>(stride) * (w + 2 * r), 7), tmpl(w * w, 9);
            std::vector<uint32_t> out(side * side);
            sad_window(tmpl.data(), w, img.data() + r * stride + r, stride, w, w, r, out.data());
            for (uint32_t v : out)
                assert_int_equal(v, 2u * w * w);
        }
}

static void test_downsample_matches_scalar(void**) {
    std::mt19937 rng(3);
    for (int w : {16, 30, 64, 641}) {
        const int h = 9;
        std::vector<uint8_t> src(static_cast<size_t>(w) * h);
        for (auto& p : src)
            p = static_cast<uint8_t>(rng());
        const ImageView v{src.data(), w, h, w};
        std::vector<uint8_t> d1((w / 2) * (h / 2)), d2((w / 2) * (h / 2));
        downsample2(v, d1.data(), w / 2);
        downsample2_scalar(v, d2.data(), w / 2);
        assert_memory_equal(d1.data(), d2.data(), d1.size());
        for (int y = 0; y < h / 2; ++y)  // the rounded mean of each 2 x 2 block
            for (int x = 0; x < w / 2; ++x) {
                const uint8_t* q = src.data() + 2 * y * w + 2 * x;
                assert_int_equal(d2[y * (w / 2) + x], (q[0] + q[1] + q[w] + q[w + 1] + 2) >> 2);
            }
        // Rounding: (1 + 2 + 3 + 4 + 2) >> 2 = 3.
        const uint8_t q[4] = {1, 2, 3, 4};
        uint8_t o = 0;
        downsample2(ImageView{q, 2, 2, 2}, &o, 1);
        assert_int_equal(o, 3);
    }
}

static void test_gain_matches_scalar(void**) {
    std::mt19937 rng(5);
    const int n = 1003;  // not a multiple of 8: the tail runs too
    std::vector<uint8_t> a(n), b;
    std::vector<uint16_t> g(n);
    for (int i = 0; i < n; ++i) {
        a[i] = static_cast<uint8_t>(rng());
        g[i] = static_cast<uint16_t>(rng() % 1200);  // gains 0 .. 4.7
    }
    g[0] = 256;
    g[1] = 32767;  // the largest gain (128x): saturates
    a[1] = 255;
    b = a;
    const uint8_t first = a[0];
    apply_gain(a.data(), g.data(), n);
    const std::vector<uint8_t> before = b;
    apply_gain_scalar(b.data(), g.data(), n);
    assert_memory_equal(a.data(), b.data(), n);
    for (int i = 0; i < n; ++i) {  // Q8 gain, rounded, saturated
        const long v = std::lround(before[i] * (g[i] / 256.0) + 1e-9);
        assert_int_equal(b[i], v > 255 ? 255 : v);
    }
    assert_int_equal(a[0], first);  // gain 1.0 leaves the pixel alone
    assert_int_equal(a[1], 255);
}

static void test_lk_row_matches_scalar(void**) {
    std::mt19937 rng(9);
    std::vector<uint8_t> c0(40), c1(40), t(40);
    std::vector<int16_t> gx(40), gy(40);
    for (int trial = 0; trial < 200; ++trial) {
        for (int i = 0; i < 40; ++i) {
            c0[i] = static_cast<uint8_t>(rng());
            c1[i] = static_cast<uint8_t>(rng());
            t[i] = static_cast<uint8_t>(rng());
            gx[i] = static_cast<int16_t>(static_cast<int>(rng() % 1021) - 510);
            gy[i] = static_cast<int16_t>(static_cast<int>(rng() % 1021) - 510);
        }
        if (trial == 0) {  // extremes: all 255 against template 0, full gradients
            std::fill(c0.begin(), c0.end(), 255);
            std::fill(c1.begin(), c1.end(), 255);
            std::fill(t.begin(), t.end(), 0);
            std::fill(gx.begin(), gx.end(), 510);
            std::fill(gy.begin(), gy.end(), -510);
        }
        const int n = 1 + trial % 32, fx = trial == 0 ? 0 : static_cast<int>(rng() % 256),
                  fy = static_cast<int>(rng() % 256);
        int32_t a[4] = {1, 2, 3, 4}, b[4] = {1, 2, 3, 4};
        lk_row(c0.data(), c1.data(), t.data(), gx.data(), gy.data(), n, fx, fy, a);
        lk_row_scalar(c0.data(), c1.data(), t.data(), gx.data(), gy.data(), n, fx, fy, b);
        int64_t naive[4] = {1, 2, 3, 4};  // the formula of kernels.h, in 64 bits
        for (int x = 0; x < n; ++x) {
            const int64_t h0 = c0[x] * (256 - fx) + c0[x + 1] * fx;
            const int64_t h1 = c1[x] * (256 - fx) + c1[x + 1] * fx;
            const int64_t s = (h0 * (256 - fy) + h1 * fy + 128) >> 8;
            const int64_t e = s - 256 * t[x];
            naive[0] += gx[x] * e;
            naive[1] += gy[x] * e;
            naive[2] += s;
            naive[3] += e < 0 ? -e : e;
        }
        for (int k = 0; k < 4; ++k) {
            assert_int_equal(a[k], b[k]);
            assert_int_equal(b[k], naive[k]);
        }
    }
    // A known value: fx = fy = 0 samples c0 exactly; e = 256 (c0 - t).
    int32_t o[4] = {0, 0, 0, 0};
    const uint8_t p0[9] = {10, 20, 30, 40, 50, 60, 70, 80, 90}, z[9] = {}, tt[8] = {0};
    const int16_t g[8] = {1, 1, 1, 1, 1, 1, 1, 1};
    lk_row(p0, z, tt, g, g, 8, 0, 0, o);
    assert_int_equal(o[0], 256 * (10 + 20 + 30 + 40 + 50 + 60 + 70 + 80));
    assert_int_equal(o[2], 256 * 360);
}

static void fill_random(std::mt19937& rng, std::vector<uint8_t>& v) {
    for (auto& p : v)
        p = static_cast<uint8_t>(rng());
}

static void test_lk_gradients_match_scalar_and_formula(void**) {
    std::mt19937 rng(13);
    const int stride = 80;
    std::vector<uint8_t> img(stride * 80);
    for (int m : {8, 13, 16, 32, 33, 64}) {
        for (int trial = 0; trial < 3; ++trial) {
            fill_random(rng, img);
            if (trial == 2)  // alternating 0/255 columns and rows: the largest gradients
                for (int y = 0; y < 80; ++y)
                    for (int x = 0; x < stride; ++x)
                        img[y * stride + x] = ((x + y) & 1) ? 255 : 0;
            const uint8_t* p = img.data() + 5 * stride + 7;
            std::vector<int16_t> gx(m * m), gy(m * m), hx(m * m), hy(m * m);
            int64_t a[6], b[6];
            lk_gradients(p, stride, m, gx.data(), gy.data(), a);
            lk_gradients_scalar(p, stride, m, hx.data(), hy.data(), b);
            int64_t hxx = 0, st = 0;
            for (int y = 0; y < m; ++y)
                for (int x = 0; x < m; ++x) {
                    const int i = y * m + x;
                    assert_int_equal(gx[i], hx[i]);
                    assert_int_equal(gy[i], hy[i]);
                    const int g = p[y * stride + x + 1] - p[y * stride + x - 1];
                    assert_int_equal(hx[i], g);
                    assert_int_equal(hy[i], p[(y + 1) * stride + x] - p[(y - 1) * stride + x]);
                    hxx += g * g;
                    st += p[y * stride + x];
                }
            for (int k = 0; k < 6; ++k)
                assert_int_equal(a[k], b[k]);
            assert_int_equal(b[0], hxx);
            assert_int_equal(b[5], st);
        }
    }
}

static void test_lk_patch_matches_scalar_and_formula(void**) {
    std::mt19937 rng(17);
    const int stride = 80;
    std::vector<uint8_t> cur(stride * 80), tmpl(stride * 80);
    for (int m : {8, 12, 16, 32, 40, 64}) {
        std::vector<int16_t> gx(m * m), gy(m * m);
        for (int trial = 0; trial < 4; ++trial) {
            fill_random(rng, cur);
            fill_random(rng, tmpl);
            for (int i = 0; i < m * m; ++i) {
                gx[i] = static_cast<int16_t>(static_cast<int>(rng() % 511) - 255);
                gy[i] = static_cast<int16_t>(static_cast<int>(rng() % 511) - 255);
            }
            if (trial == 0) {  // extremes: all 255 against template 0, full gradients
                std::fill(cur.begin(), cur.end(), 255);
                std::fill(tmpl.begin(), tmpl.end(), 0);
                std::fill(gx.begin(), gx.end(), 255);
                std::fill(gy.begin(), gy.end(), -255);
            }
            const int fx = static_cast<int>(rng() % 256), fy = static_cast<int>(rng() % 256);
            int64_t a[4], b[4], naive[4] = {0, 0, 0, 0};
            lk_patch(cur.data() + 3, stride, tmpl.data() + 1, stride, gx.data(), gy.data(), m, fx,
                     fy, a);
            lk_patch_scalar(cur.data() + 3, stride, tmpl.data() + 1, stride, gx.data(), gy.data(),
                            m, fx, fy, b);
            for (int y = 0; y < m; ++y)
                for (int x = 0; x < m; ++x) {
                    const uint8_t* c = cur.data() + 3 + y * stride + x;
                    const int64_t h0 = c[0] * (256 - fx) + c[1] * fx;
                    const int64_t h1 = c[stride] * (256 - fx) + c[stride + 1] * fx;
                    const int64_t s = (h0 * (256 - fy) + h1 * fy + 128) >> 8;
                    const int64_t e = s - 256 * tmpl[1 + y * stride + x];
                    naive[0] += gx[y * m + x] * e;
                    naive[1] += gy[y * m + x] * e;
                    naive[2] += s;
                    naive[3] += e < 0 ? -e : e;
                }
            for (int k = 0; k < 4; ++k) {
                assert_int_equal(a[k], b[k]);
                assert_int_equal(b[k], naive[k]);
            }
        }
    }
}

// The Lucas-Kanade step's Jacobian, numerically (after Basalt's patch
// tests): on an analytic image, the template gradients are twice the
// image's derivative, and the sums the iteration solves with change with a
// sub-pixel shift d of the sampled image as 128 H d (H = the gradients'
// Gauss-Newton matrix, gradients x2, intensities Q8), which is what makes
// H^-1 b / 128 the shift.
static double surface(double x, double y) {
    return 128 + 90 * std::sin(0.21 * x + 0.05 * y) * std::cos(0.17 * y - 0.04 * x);
}
static double surface_dx(double x, double y) {
    return 90 * (0.21 * std::cos(0.21 * x + 0.05 * y) * std::cos(0.17 * y - 0.04 * x) +
                 0.04 * std::sin(0.21 * x + 0.05 * y) * std::sin(0.17 * y - 0.04 * x));
}
static double surface_dy(double x, double y) {
    return 90 * (0.05 * std::cos(0.21 * x + 0.05 * y) * std::cos(0.17 * y - 0.04 * x) -
                 0.17 * std::sin(0.21 * x + 0.05 * y) * std::sin(0.17 * y - 0.04 * x));
}

static void test_lk_jacobian_matches_numeric(void**) {
    const int stride = 96, m = 32, ox = 20, oy = 20;
    std::vector<uint8_t> img(stride * 96);
    for (int y = 0; y < 96; ++y)
        for (int x = 0; x < stride; ++x)
            img[y * stride + x] = static_cast<uint8_t>(std::lround(surface(x, y)));
    const uint8_t* p = img.data() + oy * stride + ox;
    std::vector<int16_t> gx(m * m), gy(m * m);
    int64_t h[6];
    lk_gradients(p, stride, m, gx.data(), gy.data(), h);
    for (int y = 0; y < m; ++y)
        for (int x = 0; x < m; ++x) {
            // Quantization (+-0.5 on each side) and the central difference's
            // truncation (k^2/6 of the slope) bound the difference.
            assert_true(std::fabs(gx[y * m + x] - 2 * surface_dx(ox + x, oy + y)) < 1.5);
            assert_true(std::fabs(gy[y * m + x] - 2 * surface_dy(ox + x, oy + y)) < 1.5);
        }
    int64_t b0[4], bx[4], by[4];
    const int step = 16;  // 1/16 px
    lk_patch(p, stride, p, stride, gx.data(), gy.data(), m, 0, 0, b0);
    lk_patch(p, stride, p, stride, gx.data(), gy.data(), m, step, 0, bx);
    lk_patch(p, stride, p, stride, gx.data(), gy.data(), m, 0, step, by);
    assert_true(b0[0] == 0 && b0[1] == 0);  // no shift, no error
    const double d = step / 256.0, scale = 128.0 * static_cast<double>(h[0] + h[2]);
    const double jac[2][2] = {{(bx[0] - b0[0]) / d, (by[0] - b0[0]) / d},
                              {(bx[1] - b0[1]) / d, (by[1] - b0[1]) / d}};
    const double want[2][2] = {{128.0 * h[0], 128.0 * h[1]}, {128.0 * h[1], 128.0 * h[2]}};
    for (int r = 0; r < 2; ++r)
        for (int c = 0; c < 2; ++c)
            assert_true(std::fabs(jac[r][c] - want[r][c]) < 0.05 * scale);
}

static void test_sobel_stats_match_scalar_and_formula(void**) {
    std::mt19937 rng(19);
    const int stride = 140;
    std::vector<uint8_t> img(stride * 140);
    for (int m : {8, 13, 32, 33, 64, 128}) {
        for (int trial = 0; trial < 3; ++trial) {
            fill_random(rng, img);
            if (trial == 2)  // a checkerboard: the largest responses of both signs
                for (int y = 0; y < 140; ++y)
                    for (int x = 0; x < stride; ++x)
                        img[y * stride + x] = ((x / 2 + y) & 1) ? 255 : 0;
            const uint8_t* p = img.data() + 2 * stride + 3;
            const int delta = trial == 0 ? 8 : 300;
            int ca = 0, cb = 0, cn = 0;
            int64_t a[3], b[3], n[3] = {0, 0, 0};
            sobel_stats(p, stride, m, delta, &ca, a);
            sobel_stats_scalar(p, stride, m, delta, &cb, b);
            for (int y = 0; y < m; ++y)
                for (int x = 0; x < m; ++x) {
                    auto at = [&](int dx, int dy) { return int{p[(y + dy) * stride + x + dx]}; };
                    const int gx = at(1, -1) + 2 * at(1, 0) + at(1, 1) - at(-1, -1) -
                                   2 * at(-1, 0) - at(-1, 1);
                    const int gy = at(-1, 1) + 2 * at(0, 1) + at(1, 1) - at(-1, -1) -
                                   2 * at(0, -1) - at(1, -1);
                    cn += std::abs(gx) > delta && std::abs(gy) > delta;
                    n[0] += gx * gx;
                    n[1] += gy * gy;
                    n[2] += gx * gy;
                }
            assert_int_equal(ca, cb);
            assert_int_equal(cb, cn);
            for (int k = 0; k < 3; ++k) {
                assert_int_equal(a[k], b[k]);
                assert_int_equal(b[k], n[k]);
            }
        }
    }
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sad_matches_scalar),
        cmocka_unit_test(test_sad_window_matches_brute_force),
        cmocka_unit_test(test_downsample_matches_scalar),
        cmocka_unit_test(test_gain_matches_scalar),
        cmocka_unit_test(test_lk_row_matches_scalar),
        cmocka_unit_test(test_sad_odd_widths),
        cmocka_unit_test(test_sad_window_matches_scalar),
        cmocka_unit_test(test_sad_window_reads_only_the_window),
        cmocka_unit_test(test_lk_gradients_match_scalar_and_formula),
        cmocka_unit_test(test_lk_patch_matches_scalar_and_formula),
        cmocka_unit_test(test_sobel_stats_match_scalar_and_formula),
        cmocka_unit_test(test_lk_jacobian_matches_numeric),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
