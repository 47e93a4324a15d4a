// VO core throughput on 640x480 frames rendered from the procedural floor
// (selection + alignment + motion; decode excluded), for suelo's defaults
// and for the thesis's settings (patch 32, area 60, no min-eigen rule, mean
// of shifts). Numbers only.
//   bench_vo [frames]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include <turbojpeg.h>

#include "drivers/mjpeg_decoder.h"
#include "hal/sim/floor_view.h"
#include "vo/flat_field.h"
#include "vo/kernels.h"
#include "vo/visual_odometry.h"

using namespace suelo;
using Clock = std::chrono::steady_clock;

namespace {

double g_decode_ms = 0, g_flat_ms = 0;  // measured before the VO runs

double ms_since(Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

void run(const char* name, vo::VoParams params, const std::vector<vo::Image>& frames, int n) {
    vo::VisualOdometry odo(params, 640, 480);
    // Time selection and alignment separately on one pair, then the whole.
    vo::PatchSet ps;
    auto t0 = Clock::now();
    const int reps = 200;
    for (int i = 0; i < reps; ++i)
        vo::select_patches(frames[0].view(), params.selector, 18, ps);
    const double sel_ms = ms_since(t0) / reps;
    int used = 0;
    t0 = Clock::now();
    for (int i = 0; i < n; ++i) {
        const vo::FrameMotion m = odo.process(frames[i % frames.size()].view(), NAN);
        used += m.inliers;
    }
    const double total_ms = ms_since(t0);
    const double vo_ms = total_ms / n, pipe_ms = g_decode_ms + g_flat_ms + vo_ms;
    std::printf(
        "%-24s VO %.3f ms/frame (%.0f frames/s); selection %.3f ms per keyframe "
        "(%d patches, %llu keyframes), the rest alignment + motion; %.1f inliers\n",
        name, vo_ms, 1000.0 / vo_ms, sel_ms, ps.count,
        static_cast<unsigned long long>(odo.keyframes()), static_cast<double>(used) / (n - 1));
    std::printf("%-24s pipeline: decode + vignetting + VO %.3f ms/frame, %.0f frames/s\n", name,
                pipe_ms, 1000.0 / pipe_ms);
}

CameraGeometry bench_camera() {
    CameraGeometry cam;
    cam.fx = cam.fy = 500;
    cam.cx = 319.5;
    cam.cy = 239.5;
    cam.height_m = 0.05;
    return cam;
}

// A forward drive with a slow turn, 1.5 px per frame.
std::vector<vo::Image> render_drive(const CameraGeometry& cam) {
    sim::FloorTexture tex(21, 0.0004);
    std::vector<vo::Image> frames(40, vo::Image(640, 480));
    sim::Pose2 pose;
    for (auto& f : frames) {
        sim::render_view(tex, pose, cam, f.data(), f.width(), f.height(),
                         static_cast<size_t>(f.width()));
        pose.x += 1.5e-4 * std::cos(pose.yaw);
        pose.y += 1.5e-4 * std::sin(pose.yaw);
        pose.yaw += 0.002;
    }
    return frames;
}

// The SAD kernel alone: dispatching version against the scalar reference
// (on ARM, NEON against scalar; on x86 both are the compiler's code).
void bench_sad(const std::vector<vo::Image>& frames) {
    const vo::ImageView a = frames[0].view(), b = frames[1].view();
    uint32_t acc = 0;
    auto t0 = Clock::now();
    for (int i = 0; i < 20000; ++i)
        acc += vo::sad(a.row(100) + (i % 200), 640, b.row(101), 640, 32, 32);
    const double fast = ms_since(t0);
    t0 = Clock::now();
    for (int i = 0; i < 20000; ++i)
        acc += vo::sad_scalar(a.row(100) + (i % 200), 640, b.row(101), 640, 32, 32);
    const double ref = ms_since(t0);
    std::printf("sad 32x32: %.1f ns (%s) vs %.1f ns scalar reference: ratio %.2f  [%u]\n",
                fast * 1e6 / 20000, vo::have_neon() ? "NEON" : "dispatch", ref * 1e6 / 20000,
                ref / fast, acc & 1);
}

// The Lucas-Kanade row kernel, same comparison.
void bench_lk_row(const std::vector<vo::Image>& frames) {
    const vo::ImageView a = frames[0].view();
    std::vector<int16_t> g(32, 7);
    int32_t acc[4] = {0, 0, 0, 0};
    auto t0 = Clock::now();
    for (int i = 0; i < 200000; ++i)
        vo::lk_row(a.row(100) + (i % 300), a.row(101) + (i % 300), a.row(50), g.data(), g.data(),
                   32, i & 255, (i >> 3) & 255, acc);
    const double fast = ms_since(t0);
    t0 = Clock::now();
    for (int i = 0; i < 200000; ++i)
        vo::lk_row_scalar(a.row(100) + (i % 300), a.row(101) + (i % 300), a.row(50), g.data(),
                          g.data(), 32, i & 255, (i >> 3) & 255, acc);
    const double ref = ms_since(t0);
    std::printf("lk row 32 px: %.1f ns (%s) vs %.1f ns scalar reference: ratio %.2f  [%d]\n",
                fast * 1e6 / 200000, vo::have_neon() ? "NEON" : "dispatch", ref * 1e6 / 200000,
                ref / fast, acc[0] & 1);
}

// Decode (libjpeg-turbo to grey) and the vignetting correction, per frame,
// into g_decode_ms and g_flat_ms; false when a frame does not decode.
bool bench_decode(const std::vector<vo::Image>& frames, const CameraGeometry& cam, int n) {
    tjhandle tj = tjInitCompress();
    std::vector<std::vector<unsigned char>> jpegs;
    for (const auto& f : frames) {
        unsigned char* buf = nullptr;
        unsigned long size = 0;
        tjCompress2(tj, f.view().data, 640, 640, 480, TJPF_GRAY, &buf, &size, TJSAMP_GRAY, 80, 0);
        jpegs.emplace_back(buf, buf + size);
        tjFree(buf);
    }
    tjDestroy(tj);
    drivers::MjpegDecoder dec(640, 480);
    vo::Image out(640, 480);
    auto t0 = Clock::now();
    for (int i = 0; i < n; ++i) {
        const auto& j = jpegs[i % jpegs.size()];
        if (dec.decode(j.data(), j.size(), out.data()) != 0) return false;
    }
    const double dec_ms = ms_since(t0) / n;
    const vo::FlatField flat(cam, 640, 480, 2.0);
    t0 = Clock::now();
    for (int i = 0; i < n; ++i)
        flat.apply(out.data());
    const double flat_ms = ms_since(t0) / n;
    std::printf("decode 640x480 JPEG q80 %.3f ms/frame (%.0f frames/s), vignetting %.3f ms\n",
                dec_ms, 1000.0 / dec_ms, flat_ms);
    g_decode_ms = dec_ms;
    g_flat_ms = flat_ms;
    return true;
}

}  // namespace

int main(int argc, char** argv) {
    const int n = argc > 1 ? std::atoi(argv[1]) : 400;
    const CameraGeometry cam = bench_camera();
    const std::vector<vo::Image> frames = render_drive(cam);
    std::printf("bench_vo: %d frames of 640x480, %s kernels\n", n,
                vo::have_neon() ? "NEON" : "scalar");
    bench_sad(frames);
    bench_lk_row(frames);
    if (!bench_decode(frames, cam, n)) return 1;
    vo::VoParams suelo_params;
    suelo_params.camera = cam;
    suelo_params.selector.min_eigen = 50.0;
    run("suelo (se2, min-eig)", suelo_params, frames, n);
    vo::VoParams thesis = suelo_params;
    thesis.selector.min_eigen = 0.0;
    thesis.model = vo::MotionModel::kMean;
    thesis.predict = false;
    run("thesis thresholds+mean", thesis, frames, n);
    return 0;
}
