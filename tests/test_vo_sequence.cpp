// VisualOdometry over a rendered drive: frame-to-frame motions integrated
// along the way must land on the true end pose.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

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
                est.x += std::cos(est.yaw) * m.dx - std::sin(est.yaw) * m.dy;
                est.y += std::sin(est.yaw) * m.dx + std::cos(est.yaw) * m.dy;
                est.yaw += m.dyaw;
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
    assert_true(est.yaw == 0.2);  // no rotation from vision in the thesis's model
    assert_true(std::fabs(est.yaw - truth.yaw) > 10 * M_PI / 180.0);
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
        cmocka_unit_test(test_no_allocation_per_frame),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
