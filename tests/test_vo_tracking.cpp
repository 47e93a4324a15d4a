// Patch selection, alignment and motion on frames rendered from a procedural
// floor with known motion between them.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "tests/support/cmocka.h"
#include "tests/support/render.h"
#include "vo/kernels.h"
#include "vo/motion_estimator.h"
#include "vo/patch_selector.h"
#include "vo/patch_tracker.h"

using namespace suelo;
using namespace suelo::vo;
using test::FloorTexture;
using test::Pose2;

namespace {

constexpr int kW = 320, kH = 240;

CameraGeometry camera() {
    return test::pinhole(kW, kH, 400.0, 0.04);  // 0.1 mm per pixel
}

struct Frame {
    Image l0{kW, kH};
    Image l1{kW / 2, kH / 2};
    Pyramid pyr() const { return Pyramid{l0.view(), l1.view()}; }
    void build() { downsample2(l0.view(), l1.data(), l1.width()); }
};

void render(const FloorTexture& tex, const Pose2& pose, Frame& f, double brightness = 0) {
    test::render_view(tex, pose, camera(), f.l0, brightness);
    f.build();
}

SelectorParams selector() {
    SelectorParams s;
    s.patch = 32;
    s.area = 60;
    s.min_eigen = 50.0;
    return s;
}

TrackerParams tracker() {
    return TrackerParams{};
}

constexpr int kMargin = 16;

// Runs selection on a, tracking into b, motion estimation.
FrameMotion run_pair(const Frame& a, const Frame& b, MotionModel model, PatchSet& ps, Track* tracks,
                     double pred_dx = 0, double pred_dy = 0) {
    select_patches(a.l0.view(), selector(), kMargin, ps);
    for (int i = 0; i < ps.count; ++i)
        tracks[i] = track_patch(a.pyr(), b.pyr(), ps.patches[i], pred_dx, pred_dy, tracker());
    return estimate_motion(ps.patches.data(), tracks, ps.count, 32, camera(), model);
}

}  // namespace

static void test_selection_thesis_rule_and_min_eigen(void**) {
    FloorTexture tex(3);
    Frame f;
    render(tex, Pose2{}, f);
    PatchSet ps;
    select_patches(f.l0.view(), selector(), kMargin, ps);
    assert_int_equal(ps.areas, 4 * 3);  // (320 - 32) / 60 by (240 - 32) / 60
    assert_true(ps.count >= 10);
    for (int i = 1; i < ps.count; ++i)
        assert_true(ps.patches[i - 1].min_eigen >= ps.patches[i].min_eigen);
    // A flat floor offers nothing; stripes have edge pixels in one
    // direction only and fail both rules.
    Image flat(kW, kH), stripes(kW, kH);
    for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x) {
            flat.row(y)[x] = 128;
            stripes.row(y)[x] = static_cast<uint8_t>((x / 3) % 2 ? 200 : 40);
        }
    select_patches(flat.view(), selector(), kMargin, ps);
    assert_int_equal(ps.count, 0);
    const Patch s = score_patch(stripes.view(), 100, 100, 32, 8);
    assert_true(s.min_eigen < 1.0);
    select_patches(stripes.view(), selector(), kMargin, ps);
    assert_int_equal(ps.count, 0);
}

static void test_subpixel_translation_is_recovered(void**) {
    FloorTexture tex(5);
    const CameraGeometry cam = camera();
    const double mpp = cam.height_m / cam.fx;
    Frame a, b;
    render(tex, Pose2{}, a);
    // Forward 0.37 px and right 2.71 px: the floor moves down and left.
    const double fwd_px = 0.37, right_px = 2.71;
    render(tex, Pose2{fwd_px * mpp, -right_px * mpp, 0}, b);
    PatchSet ps;
    Track tracks[kMaxPatches];
    const FrameMotion fm = run_pair(a, b, MotionModel::kSe2, ps, tracks);
    int ok = 0;
    double worst = 0;
    for (int i = 0; i < ps.count; ++i) {
        if (tracks[i].status != TrackStatus::kOk) continue;
        ++ok;
        worst = std::fmax(worst, std::hypot(tracks[i].dx - (-right_px), tracks[i].dy - fwd_px));
    }
    std::printf("# %d/%d patches tracked, worst shift error %.4f px\n", ok, ps.count, worst);
    assert_true(ok >= ps.count - 1);
    assert_true(worst < 0.05);
    assert_true(fm.valid);
    assert_true(std::fabs(fm.dx - fwd_px * mpp) < 0.01 * mpp);
    assert_true(std::fabs(fm.dy - (-right_px * mpp)) < 0.01 * mpp);
    assert_true(std::fabs(fm.dyaw) < 1e-4);
}

static void test_rotation_and_translation_are_recovered(void**) {
    FloorTexture tex(9);
    const CameraGeometry cam = camera();
    const double mpp = cam.height_m / cam.fx;
    Frame a, b;
    render(tex, Pose2{0.01, 0.02, 0.3}, a);
    // Move 3 px forward and 1 px left in the body frame, turn 1 degree CCW.
    const double yaw = 0.3, dyaw = 1.0 * M_PI / 180.0;
    const double bx = 3 * mpp, by = 1 * mpp;
    const Pose2 p2{0.01 + std::cos(yaw) * bx - std::sin(yaw) * by,
                   0.02 + std::sin(yaw) * bx + std::cos(yaw) * by, yaw + dyaw};
    render(tex, p2, b);
    PatchSet ps;
    Track tracks[kMaxPatches];
    const FrameMotion se2 = run_pair(a, b, MotionModel::kSe2, ps, tracks);
    std::printf("# se2: dx %.3f px dy %.3f px dyaw %.4f deg, %d inliers, rms %.3f px\n",
                se2.dx / mpp, se2.dy / mpp, se2.dyaw * 180 / M_PI, se2.inliers, se2.rms_px);
    assert_true(se2.valid);
    assert_true(std::fabs(se2.dx - bx) < 0.03 * mpp);
    assert_true(std::fabs(se2.dy - by) < 0.03 * mpp);
    assert_true(std::fabs(se2.dyaw - dyaw) < 0.01 * M_PI / 180.0);
    assert_true(se2.rms_px < 0.05);
    // The thesis's mean sees no rotation; with the camera on the rotation
    // axis the mean shift still approximates the translation.
    const FrameMotion mean =
        estimate_motion(ps.patches.data(), tracks, ps.count, 32, cam, MotionModel::kMean);
    assert_true(mean.valid);
    assert_true(mean.dyaw == 0.0);
    assert_true(mean.rms_px > 10 * se2.rms_px);  // the rotation shows up as residual
}

static void test_brightness_change_does_not_bias_alignment(void**) {
    FloorTexture tex(11);
    const CameraGeometry cam = camera();
    const double mpp = cam.height_m / cam.fx;
    Frame a, b;
    render(tex, Pose2{}, a);
    render(tex, Pose2{1.5 * mpp, 0.25 * mpp, 0}, b, 12.0);  // brighter by 12 grey levels
    PatchSet ps;
    Track tracks[kMaxPatches];
    const FrameMotion fm = run_pair(a, b, MotionModel::kSe2, ps, tracks);
    assert_true(fm.valid);
    assert_true(std::fabs(fm.dx - 1.5 * mpp) < 0.03 * mpp);
    assert_true(std::fabs(fm.dy - 0.25 * mpp) < 0.03 * mpp);
}

static void test_large_motion_needs_the_prediction(void**) {
    FloorTexture tex(13);
    const CameraGeometry cam = camera();
    const double mpp = cam.height_m / cam.fx;
    Frame a, b;
    render(tex, Pose2{}, a);
    render(tex, Pose2{22.4 * mpp, 0, 0}, b);  // beyond the +/-14 px search
    PatchSet ps;
    Track tracks[kMaxPatches];
    // With a prediction close to the truth (previous frame's motion), found.
    const FrameMotion fm = run_pair(a, b, MotionModel::kSe2, ps, tracks, 0.0, 20.0);
    assert_true(fm.valid);
    assert_true(std::fabs(fm.dx - 22.4 * mpp) < 0.03 * mpp);
    // Without it the shift lies outside the search: not found, or found
    // wrong (so the prediction above is what found it).
    const FrameMotion blind = run_pair(a, b, MotionModel::kSe2, ps, tracks, 0.0, 0.0);
    std::printf("# without the prediction: valid %d, dx %.1f px (truth 22.4)\n", blind.valid,
                blind.dx / mpp);
    assert_true(!blind.valid || std::fabs(blind.dx - 22.4 * mpp) > 1.0 * mpp);
}

static void test_outliers_are_rejected(void**) {
    const CameraGeometry cam = camera();
    const double mpp = cam.height_m / cam.fx;
    Patch patches[12];
    Track tracks[12];
    for (int i = 0; i < 12; ++i) {
        patches[i].x = 20 + (i % 4) * 70;
        patches[i].y = 20 + (i / 4) * 70;
        tracks[i].status = TrackStatus::kOk;
        tracks[i].dx = 0.0;
        tracks[i].dy = 2.0;  // 2 px forward
    }
    tracks[3].dx = 9.0;  // two gross outliers (a moving shadow, a mismatch)
    tracks[7].dy = -6.0;
    tracks[10].status = TrackStatus::kAmbiguous;  // ignored
    const FrameMotion fm = estimate_motion(patches, tracks, 12, 32, cam, MotionModel::kSe2);
    assert_true(fm.valid);
    assert_int_equal(fm.tracked, 11);
    assert_int_equal(fm.inliers, 9);
    assert_true(std::fabs(fm.dx - 2.0 * mpp) < 1e-9);
    assert_true(std::fabs(fm.dy) < 1e-9);
    assert_true(std::fabs(fm.dyaw) < 1e-9);
}

static void test_relief_stretch_does_not_turn_the_fit(void**) {
    // Each patch on its own bump (+-1.5 mm at 40 mm: scale +-4 %): driving
    // 20 px forward with a small turn, the flat-floor model reads each
    // patch's translation stretched by its own scale. The rotation is common
    // to all: the fit must not take the stretch for a turn.
    const CameraGeometry cam = camera();
    const double yaw = 0.05 * M_PI / 180.0, tx = 20 * cam.height_m / cam.fx;
    Patch patches[24];
    Track tracks[24];
    uint32_t r = 99;
    for (int i = 0; i < 24; ++i) {
        patches[i].x = 10 + (i % 6) * 50;
        patches[i].y = 10 + (i / 6) * 55;
        r = r * 1664525u + 1013904223u;
        const double k = 1.0 + 0.04 * ((r >> 8) / 8388608.0 - 1.0);  // (H - h) / H
        const double u = patches[i].x + 15.5, v = patches[i].y + 15.5;
        double X = 0, Y = 0, u2 = 0, v2 = 0;
        assert_true(pixel_to_floor(cam, u, v, X, Y));
        // The true point k P, moved by the robot (t, then yaw), seen flat.
        const double px = k * X - tx, py = k * Y;
        const double qx = std::cos(yaw) * px + std::sin(yaw) * py;
        const double qy = -std::sin(yaw) * px + std::cos(yaw) * py;
        assert_true(floor_to_pixel(cam, qx / k, qy / k, u2, v2));
        tracks[i].status = TrackStatus::kOk;
        r = r * 1664525u + 1013904223u;
        tracks[i].dx = u2 - u + 0.02 * ((r >> 8) / 8388608.0 - 1.0);  // +-0.02 px noise
        tracks[i].dy = v2 - v;
    }
    const FrameMotion fm = estimate_motion(patches, tracks, 24, 32, cam, MotionModel::kSe2);
    std::printf("# relief: yaw %.4f deg (true %.4f), x %.4f mm (true %.4f)\n", fm.dyaw * 180 / M_PI,
                yaw * 180 / M_PI, fm.dx * 1e3, tx * 1e3);
    assert_true(fm.valid);
    assert_true(fm.inliers >= 20);
    assert_true(std::fabs(fm.dyaw - yaw) < 0.004 * M_PI / 180.0);
    assert_true(std::fabs(fm.dx - tx) < 0.02 * tx);
}

static void test_distortion_round_trip_and_motion(void**) {
    CameraGeometry cam;
    cam.fx = cam.fy = 420;
    cam.cx = 319.5;
    cam.cy = 239.5;
    cam.height_m = 0.055;
    cam.k1 = -0.06;
    cam.k2 = 0.01;
    cam.p1 = 0.001;
    cam.p2 = -0.0005;
    for (double u : {0.0, 100.0, 319.5, 639.0})
        for (double v : {0.0, 239.5, 479.0}) {
            double ud, vd, uu, vu;
            distort_pixel(cam, u, v, ud, vd);
            undistort_pixel(cam, ud, vd, uu, vu);
            assert_true(std::fabs(uu - u) < 1e-6 && std::fabs(vu - v) < 1e-6);
        }
    double ud, vd;
    distort_pixel(cam, 0.0, 0.0, ud, vd);
    assert_true(ud > 1.0 && vd > 1.0);  // barrel: corners pulled inwards
    // A 2 px forward motion seen through the lens: tracks measured in the
    // distorted image, motion recovered exactly once undistorted.
    Patch patches[9];
    Track tracks[9];
    for (int i = 0; i < 9; ++i) {
        patches[i].x = 40 + (i % 3) * 250;
        patches[i].y = 40 + (i / 3) * 180;
        const double u = patches[i].x + 15.5, v = patches[i].y + 15.5;
        double uu, vu, u2, v2;
        undistort_pixel(cam, u, v, uu, vu);
        distort_pixel(cam, uu, vu + 2.0, u2, v2);
        tracks[i].status = TrackStatus::kOk;
        tracks[i].dx = u2 - u;
        tracks[i].dy = v2 - v;
    }
    const FrameMotion fm = estimate_motion(patches, tracks, 9, 32, cam, MotionModel::kSe2);
    const double mpp = cam.height_m / cam.fx;
    assert_true(fm.valid);
    assert_int_equal(fm.inliers, 9);
    assert_true(std::fabs(fm.dx - 2.0 * mpp) < 1e-9);
    assert_true(std::fabs(fm.dy) < 1e-9);
    cam.k1 = cam.k2 = cam.p1 = cam.p2 = 0;  // ignoring the lens: biased
    const FrameMotion naive = estimate_motion(patches, tracks, 9, 32, cam, MotionModel::kSe2);
    assert_true(std::fabs(naive.dx - 2.0 * mpp) > 0.01 * mpp);
}

static void test_camera_model_mapping(void**) {
    CameraGeometry cam;
    cam.fx = cam.fy = 420;
    cam.cx = 319.5;
    cam.cy = 239.5;
    cam.height_m = 0.055;
    double X, Y;
    // Default mounting: image up = forward, image right = right.
    assert_true(pixel_to_floor(cam, 319.5, 239.5 - 42.0, X, Y));
    assert_true(std::fabs(X - 0.0055) < 1e-12 && std::fabs(Y) < 1e-12);
    assert_true(pixel_to_floor(cam, 319.5 + 42.0, 239.5, X, Y));
    assert_true(std::fabs(X) < 1e-12 && std::fabs(Y + 0.0055) < 1e-12);
    // A camera turned 90 degrees (image up = robot left), 2 cm ahead of the
    // rotation axis, with distortion: the two mappings invert each other.
    const double R[9] = {1, 0, 0, 0, -1, 0, 0, 0, -1};
    std::copy(R, R + 9, cam.R_bc);
    cam.t_bc[0] = 0.02;
    assert_true(pixel_to_floor(cam, 319.5, 239.5 - 42.0, X, Y));
    assert_true(std::fabs(X - 0.02) < 1e-12 && std::fabs(Y - 0.0055) < 1e-12);
    cam.k1 = -0.06;
    cam.k2 = 0.01;
    for (double u : {5.0, 320.0, 630.0})
        for (double v : {5.0, 240.0, 470.0}) {
            double u2, v2;
            assert_true(pixel_to_floor(cam, u, v, X, Y));
            assert_true(floor_to_pixel(cam, X, Y, u2, v2));
            assert_true(std::fabs(u2 - u) < 1e-6 && std::fabs(v2 - v) < 1e-6);
        }
}

static void test_forward_backward_check(void**) {
    FloorTexture tex(29);
    const CameraGeometry cam = camera();
    const double mpp = cam.height_m / cam.fx;
    Frame a, b;
    render(tex, Pose2{}, a);
    render(tex, Pose2{2.3 * mpp, -1.2 * mpp, 0}, b);
    PatchSet ps;
    Track tracks[kMaxPatches];
    run_pair(a, b, MotionModel::kSe2, ps, tracks);
    int consistent = 0, consistent_half = 0, ok = 0;
    for (int i = 0; i < ps.count; ++i) {
        if (tracks[i].status != TrackStatus::kOk) continue;
        ++ok;
        consistent += check_backward(a.l0.view(), b.l0.view(), ps.patches[i], 32, tracks[i]);
        const Pyramid pa{a.l0.view(), a.l1.view()}, pb{b.l0.view(), b.l1.view()};
        consistent_half += check_backward_half(pa, pb, ps.patches[i], 32, tracks[i]);
        Track wrong = tracks[i];
        wrong.dx += 5.0;  // a mismatch: the patch found elsewhere does not lead back
        assert_false(check_backward(a.l0.view(), b.l0.view(), ps.patches[i], 32, wrong));
        assert_false(check_backward_half(pa, pb, ps.patches[i], 32, wrong));
        wrong = tracks[i];
        wrong.dy -= 4.0;  // on the half level, 2 px off
        assert_false(check_backward_half(pa, pb, ps.patches[i], 32, wrong));
    }
    assert_true(ok >= 10);
    assert_int_equal(consistent, ok);
    assert_int_equal(consistent_half, ok);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_selection_thesis_rule_and_min_eigen),
        cmocka_unit_test(test_subpixel_translation_is_recovered),
        cmocka_unit_test(test_rotation_and_translation_are_recovered),
        cmocka_unit_test(test_brightness_change_does_not_bias_alignment),
        cmocka_unit_test(test_large_motion_needs_the_prediction),
        cmocka_unit_test(test_outliers_are_rejected),
        cmocka_unit_test(test_relief_stretch_does_not_turn_the_fit),
        cmocka_unit_test(test_distortion_round_trip_and_motion),
        cmocka_unit_test(test_camera_model_mapping),
        cmocka_unit_test(test_forward_backward_check),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
