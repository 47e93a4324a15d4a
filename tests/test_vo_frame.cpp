// The whole-frame estimate (vo/frame_aligner.h), the fusion of two
// estimates by their information (vo/estimate_fusion.h) and the simulator's
// polished-tile floor (hal/sim/floor_texture.h) it is meant for.
#include <cmath>
#include <cstdio>
#include <cstring>

#include "hal/sim/floor_texture.h"
#include "tests/support/cmocka.h"
#include "tests/support/render.h"
#include "vo/estimate_fusion.h"
#include "vo/frame_aligner.h"
#include "vo/kernels.h"
#include "vo/visual_odometry.h"

using namespace suelo;
using namespace suelo::vo;

namespace {

constexpr int kW = 640, kH = 480;

CameraGeometry camera() {
    return test::pinhole(kW, kH, 420.0, 0.055);  // the robot's: 0.131 mm per pixel
}

struct Frame {
    Image l0{kW, kH};
    Image l1{kW / 2, kH / 2};
    void build() { downsample2(l0.view(), l1.data(), l1.width()); }
};

FrameAlignParams params(int level) {
    FrameAlignParams p;
    p.mode = FrameAlignMode::kAlways;
    p.level = level;
    p.iterations = 20;
    return p;
}

// Stripes across the direction phi (radians, image x towards y), period
// lambda px: nothing varies along them.
void stripes(Frame& f, double phi, double lambda, double shift_px) {
    const double nx = std::cos(phi), ny = std::sin(phi);
    for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x) {
            const double s = (x * nx + y * ny - shift_px) * 2 * M_PI / lambda;
            f.l0.row(y)[x] = static_cast<uint8_t>(std::lround(128 + 60 * std::sin(s)));
        }
    f.build();
}

}  // namespace

// A known rotation and translation of the procedural floor, from the warp
// the aligner finds on 80 x 60 and 160 x 120, carried to robot motion
// through the camera model: within 0.02 mm (0.15 px at full resolution)
// and 0.02 deg.
static void test_whole_frame_recovers_a_known_motion(void** /*state*/) {
    const test::FloorTexture tex(5, 0.0008);
    const test::Pose2 a{0.010, -0.004, 0.2};
    const Se2 truth{0.0009, -0.0006, 1.2 * M_PI / 180.0};
    double x = a.x, y = a.y, yaw = a.yaw;
    compose_se2(x, y, yaw, truth.x, truth.y, truth.yaw);
    Frame fa, fb;
    test::render_view(tex, a, camera(), fa.l0);
    test::render_view(tex, test::Pose2{x, y, yaw}, camera(), fb.l0);
    fa.build();
    fb.build();
    for (int level : {2, 3}) {
        FrameAligner aligner(params(level), kW / 2, kH / 2);
        const FrameMotionModel model(camera(), kW, kH, level);
        aligner.set_reference(fa.l1.view(), nullptr);
        const FrameAlignResult r = aligner.align(fb.l1.view(), model.warp_for(Se2{}));
        assert_true(r.ok);
        Se2 m;
        double jac[3][3];
        assert_true(model.motion_for(r.warp, Se2{}, m, jac));
        std::printf(
            "level %d: %d iterations, rms %.3f: %.4f %.4f mm %.4f deg (truth %.4f %.4f "
            "%.4f)\n",
            level, r.iterations, r.rms, m.x * 1e3, m.y * 1e3, m.yaw * 180 / M_PI, truth.x * 1e3,
            truth.y * 1e3, truth.yaw * 180 / M_PI);
        assert_true(std::fabs(m.x - truth.x) < 2e-5);
        assert_true(std::fabs(m.y - truth.y) < 2e-5);
        assert_true(std::fabs(m.yaw - truth.yaw) < 0.02 * M_PI / 180.0);
    }
}

// On stripes the shift along them is not seen: the information's
// translation block is rank 1 with its null direction along the stripes
// (the rotation, which turns the stripes, is seen), and fused with a
// patch/gyro estimate the result keeps that estimate's shift along the
// stripes and takes the frame's across them.
static void test_stripes_leave_the_shift_along_them_to_the_other_estimate(void** /*state*/) {
    const double phi = 30.0 * M_PI / 180.0;  // across-stripe direction
    Frame fa, fb;
    stripes(fa, phi, 64.0, 0.0);
    stripes(fb, phi, 64.0, 8.0);  // 8 px across: 1 px at level 3
    FrameAligner aligner(params(3), kW / 2, kH / 2);
    aligner.set_reference(fa.l1.view(), nullptr);
    const FrameAlignResult r = aligner.align(fb.l1.view(), ImageWarp{});
    assert_true(r.ok);
    const double nx = std::cos(phi), ny = std::sin(phi);  // across
    const double ax = -ny, ay = nx;                       // along
    auto quad = [&](double ux, double uy) {
        return ux * (r.info[0][0] * ux + r.info[0][1] * uy) +
               uy * (r.info[1][0] * ux + r.info[1][1] * uy);
    };
    const double across = quad(nx, ny), along = quad(ax, ay);
    std::printf(
        "stripes: %d iterations, warp %.4f %.4f px %.5f deg; information across %.4g, "
        "along %.4g, rotation %.4g\n",
        r.iterations, r.warp.tx, r.warp.ty, r.warp.theta * 180 / M_PI, across, along, r.info[2][2]);
    assert_true(across > 1e3);
    assert_true(along < 1e-4 * across);  // a tenth of a degree off the stripes
    assert_true(r.info[2][2] > 1e3);     // stripes that turn are seen turning
    assert_true(std::fabs(r.warp.tx * nx + r.warp.ty * ny - 1.0) < 0.02);

    // The other estimate: the true 1 px across, and 0.7 px along, weakly.
    Estimate3 other, whole, fused;
    other.x[0] = 1.0 * nx + 0.7 * ax;
    other.x[1] = 1.0 * ny + 0.7 * ay;
    other.info[0][0] = other.info[1][1] = 1.0;  // 1 px sigma
    other.info[2][2] = 1e4;
    whole.x[0] = r.warp.tx;
    whole.x[1] = r.warp.ty;
    whole.x[2] = r.warp.theta;
    std::memcpy(whole.info, r.info, sizeof whole.info);
    assert_true(fuse_estimates(other, whole, fused));
    const double f_along = fused.x[0] * ax + fused.x[1] * ay;
    const double f_across = fused.x[0] * nx + fused.x[1] * ny;
    std::printf("fused: along %.4f (other 0.7), across %.4f (truth 1)\n", f_along, f_across);
    assert_true(std::fabs(f_along - 0.7) < 1e-3);
    assert_true(std::fabs(f_across - 1.0) < 0.02);
}

// The fusion against hand-computed cases: diagonal, each estimate blind in
// one direction; and a correlated one.
static void test_fusion_by_information(void** /*state*/) {
    Estimate3 a, b, f;
    a.x[0] = 1;
    a.x[1] = 2;
    a.x[2] = 0.1;
    a.info[0][0] = 1;
    a.info[1][1] = 4;  // a knows nothing of the yaw
    b.x[0] = 3;
    b.x[1] = 0;
    b.x[2] = 0.2;
    b.info[0][0] = 1;
    b.info[2][2] = 2;  // b nothing of y
    assert_true(fuse_estimates(a, b, f));
    assert_true(std::fabs(f.x[0] - 2.0) < 1e-12);  // (1 * 1 + 1 * 3) / 2
    assert_true(std::fabs(f.x[1] - 2.0) < 1e-12);  // a's alone
    assert_true(std::fabs(f.x[2] - 0.2) < 1e-12);  // b's alone
    assert_true(f.info[0][0] == 2 && f.info[1][1] == 4 && f.info[2][2] == 2);

    // A = [[2 1 0] [1 2 0] [0 0 1]] at 0, B = I at (3, 0, 0):
    // (A + B) s = B (b - a) = (3, 0, 0) -> s = (9/8, -3/8, 0).
    Estimate3 c, d;
    c.info[0][0] = c.info[1][1] = 2;
    c.info[0][1] = c.info[1][0] = 1;
    c.info[2][2] = 1;
    d.x[0] = 3;
    d.info[0][0] = d.info[1][1] = d.info[2][2] = 1;
    assert_true(fuse_estimates(c, d, f));
    assert_true(std::fabs(f.x[0] - 1.125) < 1e-12);
    assert_true(std::fabs(f.x[1] + 0.375) < 1e-12);
    assert_true(std::fabs(f.x[2]) < 1e-12);

    // Both blind along y: refused, the first estimate kept.
    Estimate3 e = a, g = b;
    e.info[1][1] = 0;
    e.info[2][2] = 1;
    assert_false(fuse_estimates(e, g, f));
    assert_true(f.x[0] == e.x[0] && f.x[1] == e.x[1]);
}

// The polished-tile floor: joints every grout period, as wide as set and
// darkened by the set fraction; nowhere else. The marble is pale and faint.
static void test_sim_floor_joints_at_the_configured_period(void** /*state*/) {
    const sim::FloorRaster marble =
        sim::FloorRaster::procedural(sim::MarbleTexture(3, 0.04, 35.0), 1024, 0.0001);
    const sim::FloorRaster tiles = marble.with_joints(300, 12, 0.5);  // 30 mm, 1.2 mm wide
    double sum = 0, sum2 = 0;
    int joints = 0, starts = 0;
    bool prev = false;
    for (int x = 0; x < 1024; ++x) {
        // At the texel (1 % of the next one): a row between the horizontal joints.
        const float X = (x + 0.01f) * 1e-4f, Y = 0.0155f;
        const float plain = marble.at(X, Y), laid = tiles.at(X, Y);
        sum += plain;
        sum2 += plain * plain;
        const bool joint = laid < 0.75f * plain;
        assert_int_equal(joint, x % 300 < 12);
        if (joint) assert_true(std::fabs(laid - 0.5f * plain) <= 3.0f);
        if (joint && !prev) ++starts;
        joints += joint;
        prev = joint;
    }
    assert_int_equal(starts, 4);  // at 0, 30, 60 and 90 mm
    assert_int_equal(joints, 4 * 12);
    const double mean = sum / 1024, sd = std::sqrt(sum2 / 1024 - mean * mean);
    std::printf("marble: mean %.1f, sd %.1f grey levels\n", mean, sd);
    assert_true(mean > 180 && mean < 215);
    assert_true(sd > 1.0 && sd < 20.0);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_whole_frame_recovers_a_known_motion),
        cmocka_unit_test(test_stripes_leave_the_shift_along_them_to_the_other_estimate),
        cmocka_unit_test(test_fusion_by_information),
        cmocka_unit_test(test_sim_floor_joints_at_the_configured_period),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
