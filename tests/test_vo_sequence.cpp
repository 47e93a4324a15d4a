// VisualOdometry over a rendered drive: frame-to-frame motions integrated
// along the way must land on the true end pose.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "base/se2.h"
#include "tests/support/alloc_counter.h"
#include "tests/support/cmocka.h"
#include "tests/support/render.h"
#include "vo/visual_odometry.h"

using namespace suelo;
using test::Pose2;

namespace {

vo::VoParams params() {
    vo::VoParams p;
    p.camera.fx = p.camera.fy = 400.0;
    p.camera.cx = 159.5;
    p.camera.cy = 119.5;
    p.camera.height_m = 0.04;
    p.selector.min_eigen = 50.0;
    return p;
}

// Drives forward with a turn, 4 px per frame (fast: needs the prediction to
// stay comfortably inside the search), and returns the integrated estimate.
Pose2 drive(vo::MotionModel model, int frames, Pose2& truth, int& invalid) {
    vo::VoParams p = params();
    p.model = model;
    vo::VisualOdometry odo(p, 320, 240);
    test::FloorTexture tex(17);
    vo::Image img(320, 240);
    Pose2 est = truth;
    invalid = 0;
    const double step = 4 * 1e-4, turn = 0.4 * M_PI / 180.0;
    for (int k = 0; k < frames; ++k) {
        test::render_view(tex, truth, p.camera, img);
        const vo::FrameMotion m = odo.process(img.view(), NAN);
        if (k > 0) {
            if (!m.valid) {
                ++invalid;
            } else {
                compose_se2(est.x, est.y, est.yaw, m.dx, m.dy, m.dyaw);
            }
        }
        truth.x += std::cos(truth.yaw) * step;
        truth.y += std::sin(truth.yaw) * step;
        truth.yaw += turn;
    }
    // The last render was at the pose before the final increment.
    truth.yaw -= turn;
    truth.x -= std::cos(truth.yaw) * step;
    truth.y -= std::sin(truth.yaw) * step;
    return est;
}

}  // namespace

static void test_integrated_drive_matches_truth(void**) {
    Pose2 truth{0.0, 0.0, 0.2};
    int invalid = 0;
    const Pose2 est = drive(vo::MotionModel::kSe2, 40, truth, invalid);
    const double dist = 39 * 4e-4;
    const double err = std::hypot(est.x - truth.x, est.y - truth.y);
    std::printf("# 39 steps, %.2f mm driven: end error %.4f mm (%.3f %%), yaw error %.4f deg\n",
                dist * 1e3, err * 1e3, 100 * err / dist, (est.yaw - truth.yaw) * 180 / M_PI);
    assert_int_equal(invalid, 0);
    assert_true(err / dist < 0.005);  // under 0.5 % of the distance
    assert_true(std::fabs(est.yaw - truth.yaw) < 0.05 * M_PI / 180.0);
}

static void test_mean_model_misses_the_turn(void**) {
    Pose2 truth{0.0, 0.0, 0.2};
    int invalid = 0;
    const Pose2 est = drive(vo::MotionModel::kMean, 40, truth, invalid);
    assert_int_equal(invalid, 0);
    // The thesis's model measures no rotation (the turn is missed below),
    // but the distance driven it does measure, from the mean shift.
    const double dist = 39 * 4e-4, measured = std::hypot(est.x, est.y);
    std::printf("# mean model: %.3f of %.3f mm measured\n", measured * 1e3, dist * 1e3);
    assert_true(std::fabs(measured - dist) < 0.01 * dist);
    assert_true(std::fabs(est.yaw - truth.yaw) > 10 * M_PI / 180.0);
}

// Drives straight at 4 px a frame (90 fps) with a camera stall of `gap`
// frames in the middle; dt passed to process() when `timed`. Returns the
// end error in metres.
double drive_through_a_stall(int gap, bool timed, int& predicted) {
    vo::VisualOdometry odo(params(), 320, 240);
    test::FloorTexture tex(31);
    vo::Image img(320, 240);
    const double step = 4e-4, period = 1.0 / 90;
    Pose2 truth{0.0, 0.0, 0.3}, est = truth;
    predicted = 0;
    int since = 0;  // frames since the last one delivered
    for (int k = 0; k < 30 + gap; ++k, ++since) {
        if (k >= 15 && k < 15 + gap) {  // the stall: no frame
            truth.x += std::cos(truth.yaw) * step;
            truth.y += std::sin(truth.yaw) * step;
            continue;
        }
        test::render_view(tex, truth, params().camera, img);
        const vo::FrameMotion m = odo.process(img.view(), NAN, timed ? since * period : NAN);
        since = 0;
        predicted += m.predicted;
        compose_se2(est.x, est.y, est.yaw, m.dx, m.dy, m.dyaw);
        truth.x += std::cos(truth.yaw) * step;
        truth.y += std::sin(truth.yaw) * step;
    }
    truth.x -= std::cos(truth.yaw) * step;  // the last render was before the last step
    truth.y -= std::sin(truth.yaw) * step;
    return std::hypot(est.x - truth.x, est.y - truth.y);
}

// Issue 12.4: each camera stall lost the distance driven during it. The
// motion model over the gap (the last velocity times the time since the
// previous frame) predicts the shift, and tracking from the keyframe
// measures it.
static void test_a_camera_stall_is_bridged(void**) {
    int predicted = 0;
    const double bridged = drive_through_a_stall(20, true, predicted);
    const double lost = drive_through_a_stall(20, false, predicted);
    std::printf(
        "# stall of 20 frames (8 mm): end error %.3f mm with the gap's time, %.3f mm "
        "without\n",
        bridged * 1e3, lost * 1e3);
    assert_true(bridged < 0.1e-3);  // measured across the gap
    assert_true(lost > 2e-3);       // without the time, the gap's distance is lost
}

// Across a gap the gyro's rotation (the hint) checks the wide search's
// match: one that disagrees is refused and the motion model stands in; one
// that agrees is measured, flagged as measured across a gap.
static void test_the_gyro_refutes_a_match_across_a_gap(void**) {
    test::FloorTexture tex(41);
    vo::Image img(320, 240);
    for (double wrong_deg : {0.0, 3.0}) {
        vo::VisualOdometry odo(params(), 320, 240);
        const double step = 4e-4, period = 1.0 / 90;
        int k = 0;
        for (; k < 10; ++k) {
            test::render_view(tex, Pose2{k * step, 0, 0}, params().camera, img);
            odo.process(img.view(), 0.0, period);
        }
        k += 20;  // a stall of 20 frames, straight on
        test::render_view(tex, Pose2{k * step, 0, 0}, params().camera, img);
        const vo::FrameMotion m = odo.process(img.view(), wrong_deg * M_PI / 180.0, 21 * period);
        if (wrong_deg == 0.0) {
            assert_true(m.valid);
            assert_true(m.after_gap);
            assert_true(m.gap_supported);  // most of the keyframe's patches found again
            assert_false(m.predicted);
            assert_true(std::fabs(m.dx - 21 * step) < 0.05e-3);
            assert_int_equal(odo.gap_rejects(), 0);
        } else {
            assert_false(m.valid);
            assert_true(m.predicted);  // the velocity over the gap, the gyro's rotation
            assert_true(std::fabs(m.dyaw - wrong_deg * M_PI / 180.0) < 1e-12);
            assert_true(std::fabs(m.dx - 21 * step) < 0.05e-3);
            assert_int_equal(odo.gap_rejects(), 1);
        }
        // The next frame, one interval on, is measured as usual.
        ++k;
        test::render_view(tex, Pose2{k * step, 0, 0}, params().camera, img);
        const vo::FrameMotion n = odo.process(img.view(), 0.0, period);
        assert_true(n.valid);
        assert_false(n.after_gap);
        assert_false(n.gap_supported);
    }
}

// When even the predicted search fails (nothing to track), the motion model
// stands in, flagged, for at most max_predict_s in a row.
static void test_prediction_stands_in_when_tracking_fails(void**) {
    vo::VoParams p = params();
    p.max_predict_s = 0.05;
    vo::VisualOdometry odo(p, 320, 240);
    test::FloorTexture tex(37);
    vo::Image img(320, 240), blank(320, 240);
    for (int k = 0; k < 5; ++k) {
        test::render_view(tex, Pose2{k * 4e-4, 0, 0}, p.camera, img);
        odo.process(img.view(), NAN, 1.0 / 90);
    }
    std::fill(blank.data(), blank.data() + 320 * 240, 128);
    const vo::FrameMotion a = odo.process(blank.view(), NAN, 2.0 / 90);
    assert_false(a.valid);
    assert_true(a.predicted);
    assert_true(std::fabs(a.dx - 8e-4) < 0.4e-4);  // 4 px a frame over two frames' time
    assert_true(std::fabs(a.dy) < 0.4e-4);
    int more = 0;
    for (int k = 0; k < 10; ++k)
        more += odo.process(blank.view(), NAN, 1.0 / 90).predicted;
    assert_int_equal(more, 2);  // 0.022 s so far: two more frames fit in 0.05 s
    assert_int_equal(odo.predicted(), 3);
    // Without the frames' times nothing stands in (how long would it cover?).
    vo::VisualOdometry untimed(p, 320, 240);
    for (int k = 0; k < 5; ++k) {
        test::render_view(tex, Pose2{k * 4e-4, 0, 0}, p.camera, img);
        untimed.process(img.view(), NAN);
    }
    const vo::FrameMotion b = untimed.process(blank.view(), NAN);
    assert_false(b.valid);
    assert_false(b.predicted);
    assert_true(b.dx == 0.0 && b.dy == 0.0);
}

static void test_keyframes_follow_the_patches_that_track(void**) {
    // The rule: against the most inliers the keyframe has had.
    const vo::VoParams p = params();
    assert_false(vo::needs_keyframe(p, 2.0, 0.0, 22, 22));  // 22 of 64 selected, all tracking
    assert_true(vo::needs_keyframe(p, 2.0, 0.0, 12, 22));   // lost nearly half of them
    assert_true(vo::needs_keyframe(p, 10.5, 0.0, 22, 22));  // moved too far
    assert_true(vo::needs_keyframe(p, 0.0, 0.06, 22, 22));  // turned past 3 deg
    // In a sequence: the right half of the view is new noise in every frame
    // (the patches chosen there never track again), the left half a floor
    // moving 1 px a frame. About half the selected patches are inliers, the
    // frames should still be measured against a keyframe per 10 px, not
    // chained frame to frame.
    vo::VisualOdometry odo(p, 320, 240);
    test::FloorTexture tex(23);
    vo::Image img(320, 240);
    Pose2 truth{0.0, 0.0, 0.0};
    uint32_t r = 12345;
    int valid = 0;
    for (int k = 0; k < 30; ++k) {
        test::render_view(tex, truth, p.camera, img);
        for (int y = 0; y < 240; ++y)
            for (int x = 160; x < 320; ++x) {
                r = r * 1664525u + 1013904223u;
                img.row(y)[x] = static_cast<uint8_t>(64 + (r >> 25));
            }
        valid += odo.process(img.view(), NAN).valid;
        truth.x += 1e-4;
    }
    std::printf("# 30 frames, half the view untrackable: %llu keyframes, %d measured\n",
                static_cast<unsigned long long>(odo.keyframes()), valid);
    assert_int_equal(valid, 29);
    assert_true(odo.keyframes() <= 5);
}

static void test_no_allocation_per_frame(void**) {
    vo::VisualOdometry odo(params(), 320, 240);  // allocates here, once
    test::FloorTexture tex(23);
    std::vector<vo::Image> frames(3, vo::Image(320, 240));
    for (int i = 0; i < 3; ++i)
        test::render_view(tex, Pose2{i * 3e-4, 0, 0}, params().camera, frames[i]);
    const long before = test::allocations();
    int valid = 0;
    for (int k = 0; k < 30; ++k)
        valid += odo.process(frames[k % 3].view(), NAN).valid;
    assert_int_equal(test::allocations() - before, 0);
    assert_true(valid >= 20);                       // the frames were really processed
    assert_true(test::allocation_counter_works());  // so a zero means something
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_integrated_drive_matches_truth),
        cmocka_unit_test(test_mean_model_misses_the_turn),
        cmocka_unit_test(test_a_camera_stall_is_bridged),
        cmocka_unit_test(test_the_gyro_refutes_a_match_across_a_gap),
        cmocka_unit_test(test_prediction_stands_in_when_tracking_fails),
        cmocka_unit_test(test_keyframes_follow_the_patches_that_track),
        cmocka_unit_test(test_no_allocation_per_frame),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
