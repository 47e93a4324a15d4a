// Fixed-point kernels: the dispatching versions (NEON on ARM) must equal the
// scalar references bit for bit. On x86 both names run the scalar code, so
// this test is meaningful under qemu-arm-static, where make test-arm runs it.
#include <algorithm>
#include <cstdio>
#include <random>
#include <vector>

#include "tests/support/cmocka.h"
#include "vo/kernels.h"

using namespace suelo::vo;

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
                assert_int_equal(sad(pa, 200, pb, 200, w, h), sad_scalar(pa, 200, pb, 200, w, h));
                ++cases;
            }
            assert_int_equal(sad(zeros.data(), 200, full.data(), 200, w, h),
                             static_cast<uint32_t>(255 * w * h));
        }
    }
    assert_int_equal(cases, 8 * 6 * 3);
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
    g[1] = 65535;  // saturates
    a[1] = 255;
    b = a;
    const uint8_t first = a[0];
    apply_gain(a.data(), g.data(), n);
    apply_gain_scalar(b.data(), g.data(), n);
    assert_memory_equal(a.data(), b.data(), n);
    assert_int_equal(a[0], first);  // gain 1.0 leaves the pixel alone
    assert_int_equal(a[1], 255);
}

static void test_lk_row_matches_scalar(void**) {
    std::mt19937 rng(9);
    std::vector<uint8_t> c0(40), c1(40), t(40);
    std::vector<int16_t> gx(40), gy(40);
    int cases = 0;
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
        for (int k = 0; k < 4; ++k)
            assert_int_equal(a[k], b[k]);
        ++cases;
    }
    // A known value: fx = fy = 0 samples c0 exactly; e = 256 (c0 - t).
    int32_t o[4] = {0, 0, 0, 0};
    const uint8_t p0[9] = {10, 20, 30, 40, 50, 60, 70, 80, 90}, z[9] = {}, tt[8] = {0};
    const int16_t g[8] = {1, 1, 1, 1, 1, 1, 1, 1};
    lk_row(p0, z, tt, g, g, 8, 0, 0, o);
    assert_int_equal(o[0], 256 * (10 + 20 + 30 + 40 + 50 + 60 + 70 + 80));
    assert_int_equal(o[2], 256 * 360);
    assert_int_equal(cases, 200);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sad_matches_scalar),
        cmocka_unit_test(test_sad_window_matches_brute_force),
        cmocka_unit_test(test_downsample_matches_scalar),
        cmocka_unit_test(test_gain_matches_scalar),
        cmocka_unit_test(test_lk_row_matches_scalar),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
