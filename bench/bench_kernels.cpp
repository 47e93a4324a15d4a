// The fixed-point kernels, each against its scalar reference, on the sizes
// the tracker uses: ns per call here (numbers only). On ARM under the
// instruction counter (make bench-arm-budget) the same calls are counted:
//   bench_kernels            time every kernel, dispatching vs scalar
//   bench_kernels --calls    print how many calls --run makes of each
//   bench_kernels --run      make those calls and print nothing
#include <chrono>
#include <cstdio>
#include <cstring>
#include <random>
#include <vector>

#include "vo/kernels.h"

using namespace suelo::vo;
using Clock = std::chrono::steady_clock;

namespace {

constexpr int kCalls = 200;
constexpr int kW = 640, kH = 480;

struct Data {
    std::vector<uint8_t> a, b, frame;
    std::vector<uint16_t> gain;
    std::vector<int16_t> gx, gy;
    Data() : a(kW * kH), b(kW * kH), frame(kW * kH), gain(kW * kH), gx(64 * 64), gy(64 * 64) {
        std::mt19937 rng(1);
        for (size_t i = 0; i < a.size(); ++i) {
            a[i] = static_cast<uint8_t>(rng());
            b[i] = static_cast<uint8_t>(rng());
            gain[i] = static_cast<uint16_t>(256 + rng() % 256);
        }
        for (size_t i = 0; i < gx.size(); ++i) {
            gx[i] = static_cast<int16_t>(static_cast<int>(rng() % 511) - 255);
            gy[i] = static_cast<int16_t>(static_cast<int>(rng() % 511) - 255);
        }
    }
};

struct Kernel {
    const char* name;
    void (*fast)(Data&, int);
    void (*scalar)(Data&, int);
};

uint32_t g_sink = 0;  // keeps the results alive

const uint8_t* at(const std::vector<uint8_t>& v, int x, int y) {
    return v.data() + y * kW + x;
}

// The tracker's calls: the coarse search (16 x 16 on the half-resolution
// level, +/-3), the fine search (32 x 32, +/-1), the backward check (+/-2),
// for the thesis's 32 px patches and the default 24 px ones.
template <int W, int R, bool Fast>
__attribute__((noinline)) void window(Data& d, int i) {
    uint32_t out[(2 * 7 + 1) * (2 * 7 + 1)];
    (Fast ? sad_window : sad_window_scalar)(at(d.a, 50 + i % 100, 60), kW, at(d.b, 60, 70 + i % 50),
                                            kW, W, W, R, out);
    g_sink += out[0];
}

template <bool Fast>
__attribute__((noinline)) void single_sad(Data& d, int i) {
    g_sink += (Fast ? sad : sad_scalar)(at(d.a, i % 100, 10), kW, at(d.b, 7, 20), kW, 32, 32);
}

template <bool Fast>
__attribute__((noinline)) void gradients(Data& d, int i) {
    int64_t sums[6];
    (Fast ? lk_gradients : lk_gradients_scalar)(at(d.a, 20 + i % 50, 30), kW, 32, d.gx.data(),
                                                d.gy.data(), sums);
    g_sink += static_cast<uint32_t>(sums[0]);
}

template <bool Fast>
__attribute__((noinline)) void patch_iteration(Data& d, int i) {
    int64_t out[4];
    (Fast ? lk_patch : lk_patch_scalar)(at(d.a, 20 + i % 50, 30), kW, at(d.b, 40, 50), kW,
                                        d.gx.data(), d.gy.data(), 32, i & 255, (i * 7) & 255, out);
    g_sink += static_cast<uint32_t>(out[0]);
}

template <bool Fast>
__attribute__((noinline)) void sobel(Data& d, int i) {
    int count = 0;
    int64_t sums[3];
    (Fast ? sobel_stats : sobel_stats_scalar)(at(d.a, 20 + i % 50, 30), kW, 32, 8, &count, sums);
    g_sink += static_cast<uint32_t>(count + sums[0]);
}

template <bool Fast>
__attribute__((noinline)) void gain(Data& d, int) {
    // In place, again and again: the cost does not depend on the values.
    (Fast ? apply_gain : apply_gain_scalar)(d.frame.data(), d.gain.data(), kW * kH);
    g_sink += d.frame[1000];
}

template <bool Fast>
__attribute__((noinline)) void downsample(Data& d, int) {
    const ImageView v{d.a.data(), kW, kH, kW};
    (Fast ? downsample2 : downsample2_scalar)(v, d.frame.data(), kW / 2);
    g_sink += d.frame[100];
}

template <bool Fast>
__attribute__((noinline)) void light(Data& d, int) {
    // The frame's light: every 4th row of the half-resolution level.
    g_sink += (Fast ? block_sum : block_sum_scalar)(d.a.data(), 4 * kW, kW / 2, kH / 8);
}

template <bool Fast>
__attribute__((noinline)) void shift_template(Data& d, int i) {
    (Fast ? add_offset : add_offset_scalar)(at(d.a, 20 + i % 50, 30), kW, 32, 32, 1 + i % 40,
                                            d.frame.data());
    g_sink += d.frame[5];
}

const Kernel kKernels[] = {
    {"sad_window 16x16 r3 (coarse)", window<16, 3, true>, window<16, 3, false>},
    {"sad_window 32x32 r1 (fine)", window<32, 1, true>, window<32, 1, false>},
    {"sad_window 32x32 r2 (backward)", window<32, 2, true>, window<32, 2, false>},
    {"sad_window 16x16 r7 (wide)", window<16, 7, true>, window<16, 7, false>},
    {"sad_window 12x12 r3 (coarse, 24 px patch)", window<12, 3, true>, window<12, 3, false>},
    {"sad_window 24x24 r1 (fine, 24 px patch)", window<24, 1, true>, window<24, 1, false>},
    {"sad_window 12x12 r2 (backward, 24 px patch)", window<12, 2, true>, window<12, 2, false>},
    {"sad 32x32", single_sad<true>, single_sad<false>},
    {"lk_gradients 32x32", gradients<true>, gradients<false>},
    {"lk_patch 32x32 (one iteration)", patch_iteration<true>, patch_iteration<false>},
    {"sobel_stats 32x32 (selection)", sobel<true>, sobel<false>},
    {"apply_gain 640x480", gain<true>, gain<false>},
    {"downsample2 640x480", downsample<true>, downsample<false>},
    {"block_sum 320x60 (light)", light<true>, light<false>},
    {"add_offset 32x32 (light step)", shift_template<true>, shift_template<false>},
};

double ns_per_call(void (*f)(Data&, int), Data& d, int calls) {
    const auto t0 = Clock::now();
    for (int i = 0; i < calls; ++i)
        f(d, i);
    return std::chrono::duration<double, std::nano>(Clock::now() - t0).count() / calls;
}

}  // namespace

int main(int argc, char** argv) {
    const char* mode = argc > 1 ? argv[1] : "";
    if (std::strcmp(mode, "--calls") == 0) {
        std::printf("%d\n", kCalls);
        return 0;
    }
    Data d;
    if (std::strcmp(mode, "--run") == 0) {
        for (const Kernel& k : kKernels)
            for (int i = 0; i < kCalls; ++i) {
                k.fast(d, i);
                k.scalar(d, i);
            }
        return g_sink == 12345 ? 1 : 0;
    }
    std::printf("bench_kernels: %s dispatch against the scalar references, ns per call\n",
                have_neon() ? "NEON" : "scalar (this build has no NEON)");
    for (const Kernel& k : kKernels) {
        const int calls = std::strstr(k.name, "640x480") ? 50 : 20000;
        const double fast = ns_per_call(k.fast, d, calls);
        const double ref = ns_per_call(k.scalar, d, calls);
        std::printf("  %-32s %10.1f ns  scalar %10.1f ns  ratio %.2f\n", k.name, fast, ref,
                    ref / fast);
    }
    return g_sink == 12345 ? 1 : 0;
}
