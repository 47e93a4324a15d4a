// The camera from a printed checkerboard on the floor (app/board_calibration.h,
// OpenCV): frames rendered here of a build whose true camera differs from the
// nominal one (another focal length and height, principal point, distortion,
// tilted), the robot turning on the board: metres per pixel within 0.3 % and
// the tilt within 0.3 deg, although the focal length is held at the nominal
// one (a board lying flat gives f / h, not each). And the refusals: no board
// in view, a board of another size, too few views. Host only (OpenCV).
#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "app/board_calibration.h"
#include "base/camera_model.h"
#include "firmware/config/camera_config.h"
#include "firmware/config/config.h"
#include "tests/support/cmocka.h"
#include "tests/support/dataset.h"
#include "tests/support/util.h"

using namespace suelo;

namespace {

constexpr int kW = 320, kH = 240;
constexpr double kPitch = 1.2, kRoll = -0.7;  // deg, the true tilt

// The true camera: 210 x 211.5 px focal length 52 mm up, where the nominal
// file says 205 px and 50 mm.
CameraGeometry true_camera() {
    Config cfg;
    Config::Camera& c = cfg.camera;
    c.fx = 210.0;
    c.fy = 211.5;
    c.cx = 161.3;
    c.cy = 118.2;
    c.k1 = -0.07;
    c.k2 = 0.01;
    c.height_above_floor_m = 0.052;
    c.mount_yaw_deg = 1.5;
    c.mount_pitch_deg = kPitch;
    c.mount_roll_deg = kRoll;
    c.offset_x_m = 0.004;
    return camera_from_config(cfg);
}

CameraGeometry nominal_camera() {
    CameraGeometry g;
    g.fx = g.fy = 205.0;
    g.cx = 159.5;
    g.cy = 119.5;
    g.height_m = 0.050;
    return g;
}

// Grey level of the floor at world (x, y): a faint texture, and the board
// (centred at the origin, a one-square white margin, the first square dark).
double floor_grey(double x, double y, const BoardSpec* b) {
    const double tex = 110 + 12 * std::sin(900 * x) * std::cos(700 * y);
    if (!b) return tex;
    const double s = b->square_mm * 1e-3;
    const double u = x + b->cols * s / 2, v = y + b->rows * s / 2;
    if (u < -s || v < -s || u > (b->cols + 1) * s || v > (b->rows + 1) * s) return tex;
    if (u < 0 || v < 0 || u >= b->cols * s || v >= b->rows * s) return 225;
    return (static_cast<int>(std::floor(u / s) + std::floor(v / s)) % 2 == 0) ? 30 : 225;
}

// One frame of the robot at (x, y, yaw), 3 x 3 samples a pixel, with noise.
std::vector<uint8_t> render(const CameraGeometry& cam, double x, double y, double yaw,
                            const BoardSpec* b, std::mt19937& rng) {
    std::normal_distribution<double> noise(0.0, 1.5);
    std::vector<uint8_t> img(kW * kH);
    const double c = std::cos(yaw), s = std::sin(yaw);
    for (int v = 0; v < kH; ++v)
        for (int u = 0; u < kW; ++u) {
            double sum = 0;
            for (int k = 0; k < 9; ++k) {
                double X = 0, Y = 0;
                pixel_to_floor(cam, u + (k % 3 - 1) / 3.0, v + (k / 3 - 1) / 3.0, X, Y);
                sum += floor_grey(x + c * X - s * Y, y + s * X + c * Y, b);
            }
            img[v * kW + u] = static_cast<uint8_t>(std::clamp(sum / 9 + noise(rng), 0.0, 255.0));
        }
    return img;
}

// A turn in place on the board, wandering a few mm: `n` frames.
std::vector<std::vector<uint8_t>> turn_on(const BoardSpec* b, int n) {
    const CameraGeometry cam = true_camera();
    std::mt19937 rng(5);
    std::vector<std::vector<uint8_t>> frames;
    for (int k = 0; k < n; ++k) {
        const double yaw = 2 * M_PI * k / n, r = 0.001 + 0.002 * (k % 3);
        frames.push_back(render(cam, r * std::cos(3.0 * k), r * std::sin(3.0 * k), yaw, b, rng));
    }
    return frames;
}

bool calibrate(const std::vector<std::vector<uint8_t>>& images, const BoardSpec& b,
               BoardCalibration& out, std::string& why) {
    std::vector<GreyFrame> frames;
    for (const auto& im : images)
        frames.push_back({im.data()});
    return calibrate_board(frames, kW, kH, b, nominal_camera(), out, why);
}

BoardSpec board(int cols, int rows) {
    BoardSpec b;
    b.cols = cols;
    b.rows = rows;
    b.square_mm = 5.0;
    return b;
}

void test_the_board_gives_scale_and_tilt(void**) {
    const BoardSpec b = board(7, 5);
    BoardCalibration cal;
    std::string why;
    assert_true(calibrate(turn_on(&b, 24), b, cal, why));
    assert_int_equal(cal.views, 24);
    const double truth = 0.052 * 2 / (210.0 + 211.5), mpp = cal.camera.metres_per_pixel();
    assert_true(std::fabs(mpp / truth - 1) < 0.003);
    // The height itself is the nominal focal length's: f / h is what is seen.
    assert_true(std::fabs(cal.height_m - 0.052 * 205.0 / 210.75) < 0.0003);
    assert_true(std::fabs(cal.camera.fy / cal.camera.fx - 211.5 / 210.0) < 0.002);
    assert_true(std::fabs(cal.pitch_deg - kPitch) < 0.3);
    assert_true(std::fabs(cal.roll_deg - kRoll) < 0.3);
    assert_true(std::fabs(cal.camera.cx - 161.3) < 3 && std::fabs(cal.camera.cy - 118.2) < 3);
    assert_true(cal.camera.k1 < -0.03);
    assert_true(cal.rms_px < 0.5);
}

void test_no_board_is_refused(void**) {
    const BoardSpec b = board(7, 5);
    BoardCalibration cal;
    std::string why;
    assert_false(calibrate(turn_on(nullptr, 4), b, cal, why));
    assert_non_null(std::strstr(why.c_str(), "no board in view"));
}

void test_a_board_of_another_size_is_refused(void**) {
    const BoardSpec printed = board(7, 5);
    const auto frames = turn_on(&printed, 4);
    BoardCalibration cal;
    std::string why;
    assert_false(calibrate(frames, board(8, 6), cal, why));
    assert_non_null(std::strstr(why.c_str(), "has 7x5 squares, not 8x6"));
    assert_false(calibrate(frames, board(6, 4), cal, why));
    assert_non_null(std::strstr(why.c_str(), "has 7x5 squares, not 6x4"));
}

void test_too_few_views_are_refused(void**) {
    const BoardSpec b = board(7, 5);
    BoardCalibration cal;
    std::string why;
    assert_false(calibrate(turn_on(&b, 5), b, cal, why));
    assert_non_null(std::strstr(why.c_str(), "only 5 of 5 frames"));
}

void test_the_board_to_print_states_its_size(void**) {
    const std::string svg = board_svg(board(7, 5));
    assert_non_null(std::strstr(svg.c_str(), "7 x 5 squares of 5 mm (35 x 25 mm)"));
    assert_non_null(std::strstr(svg.c_str(), "--squares 7x5 --square-mm 5"));
    size_t dark = 0;
    for (size_t p = 0; (p = svg.find("fill=\"black\"", p)) != std::string::npos; ++p)
        ++dark;
    assert_int_equal(dark, 18);  // 35 squares, the first dark
    assert_non_null(std::strstr(svg.c_str(), "<rect x=\"5\" y=\"5\" width=\"5\""));
    BoardSpec parsed;
    assert_true(parse_squares("9x7", parsed));
    assert_int_equal(parsed.cols, 9);
    assert_int_equal(parsed.rows, 7);
    assert_false(parse_squares("9x", parsed));
    assert_false(parse_squares("2x7", parsed));
    assert_false(parse_squares("9x7mm", parsed));
}

// The command: --board-svg writes the board, bad --squares is usage.
void test_the_command_writes_the_board(void**) {
    test::TempDir dir;
    const std::string svg = dir.file("board.svg");
    const test::CommandResult r =
        test::run_suelo("calibrate --board-svg " + svg + " --squares 9x7 --square-mm 3.5");
    assert_int_equal(r.exit_code, 0);
    assert_true(test::contains(test::read_file(svg), "9 x 7 squares of 3.5 mm (31.5 x 24.5 mm)"));
    const test::CommandResult bad =
        test::run_suelo("calibrate --board-svg " + svg + " --squares 9");
    assert_int_equal(bad.exit_code, 2);
    assert_true(test::contains(bad.output, "--squares '9' is not NxM"));
}

}  // namespace

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_the_board_gives_scale_and_tilt),
        cmocka_unit_test(test_no_board_is_refused),
        cmocka_unit_test(test_a_board_of_another_size_is_refused),
        cmocka_unit_test(test_too_few_views_are_refused),
        cmocka_unit_test(test_the_board_to_print_states_its_size),
        cmocka_unit_test(test_the_command_writes_the_board),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
