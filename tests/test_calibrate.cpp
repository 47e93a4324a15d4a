// The mounting calibration (fusion/mount_calibration.h) on a synthetic
// drive with a known build: the camera turned and off the rotation axis,
// the IMU stamped late and its gyro off in scale; the trajectory is what a
// vision-only replay with the nominal camera sees (the camera's path, in
// the frame turned by the mounting yaw), with noise. And the refusals of
// input that cannot give the calibration. And the IMU's time offset
// (imu.time_offset_ms) applied in replay: an IMU stamped late, told so,
// gives what an IMU on time gives.
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <random>
#include <sstream>
#include <vector>

#include "app/replay_runner.h"
#include "dataset/tum_file.h"
#include "fusion/mount_calibration.h"
#include "fusion/scale_check.h"
#include "tests/support/cmocka.h"
#include "tests/support/dataset.h"
#include "tests/support/util.h"

using namespace suelo;
using namespace suelo::fusion;

namespace {

constexpr double kDeg = M_PI / 180.0;

struct Build {
    double yaw_deg = 2.5, cam_x = 0.035, cam_y = -0.010;
    double delay_s = 0.015, gyro_scale = 0.02, gyro_bias = 0.01;
    int legs = 4;
    double leg_m = 0.12, turn_deg = 90;
};

struct Body {
    double t, x, y, yaw, w;
};

// Rest, then legs (0.03 m/s) and turns in place (60 deg/s), at 1 kHz.
std::vector<Body> drive(const Build& b) {
    std::vector<Body> out;
    Body s{0, 0, 0, 0, 0};
    const double dt = 1e-3;
    auto hold = [&](double T, double v, double w) {
        for (double e = 0; e < T; e += dt) {
            s.w = w;
            out.push_back(s);
            s.t += dt;
            s.x += v * std::cos(s.yaw) * dt;
            s.y += v * std::sin(s.yaw) * dt;
            s.yaw += w * dt;
        }
    };
    hold(2.0, 0, 0);
    for (int k = 0; k < b.legs; ++k) {
        if (b.leg_m > 0) hold(b.leg_m / 0.03, 0.03, 0);
        hold(0.4, 0, 0);
        if (b.turn_deg > 0) hold(b.turn_deg / 60.0, 0, 60 * kDeg);
        hold(0.4, 0, 0);
    }
    hold(1.0, 0, 0);
    return out;
}

void synthesize(const Build& b, std::vector<TrackPoint>& track, std::vector<GyroPoint>& gyro) {
    const std::vector<Body> body = drive(b);
    std::mt19937 rng(3);
    std::normal_distribution<double> n(0.0, 1.0);
    const double a = -b.yaw_deg * kDeg, ca = std::cos(a), sa = std::sin(a);
    double cx0 = 0, cy0 = 0;
    for (size_t i = 0; i < body.size(); i += 11) {  // ~90 Hz frames
        const Body& s = body[i];
        const double c = std::cos(s.yaw), si = std::sin(s.yaw);
        const double px = s.x + c * b.cam_x - si * b.cam_y, py = s.y + si * b.cam_x + c * b.cam_y;
        if (i == 0) cx0 = px, cy0 = py;
        const double dx = px - cx0, dy = py - cy0;
        track.push_back({s.t, ca * dx - sa * dy + 5e-5 * n(rng), sa * dx + ca * dy + 5e-5 * n(rng),
                         s.yaw + 0.01 * kDeg * n(rng)});
    }
    for (size_t i = 0; i < body.size(); i += 10)         // 100 Hz, stamped late
        gyro.push_back({body[i].t + 0.5e-3 + b.delay_s,  // its rate holds over the ms after t
                        (1 + b.gyro_scale) * body[i].w + b.gyro_bias + 0.001 * n(rng)});
}

bool run(const Build& b, MountCalibration& out, std::string& why) {
    std::vector<TrackPoint> track;
    std::vector<GyroPoint> gyro;
    synthesize(b, track, gyro);
    return calibrate_mount(track, gyro, MountCalibrationParams{}, out, why);
}

void test_a_known_build_is_found(void**) {
    const Build b;
    MountCalibration m;
    std::string why;
    assert_true(run(b, m, why));
    assert_true(std::fabs(m.yaw_deg.value - b.yaw_deg) < 0.05);
    assert_true(m.yaw_deg.sd > 0 && m.yaw_deg.sd < 0.3);
    assert_true(std::fabs(m.offset_x_m.value - b.cam_x) < 3e-4);
    assert_true(std::fabs(m.offset_y_m.value - b.cam_y) < 3e-4);
    assert_true(std::fabs(m.time_offset_ms.value - 1e3 * b.delay_s) < 0.5);
    assert_true(m.time_offset_ms.sd > 0 && m.time_offset_ms.sd < 1.0);
    assert_true(std::fabs(m.gyro_scale.value - b.gyro_scale) < 0.002);
    assert_true(std::fabs(m.straight_m - b.legs * b.leg_m) < 0.002);
    assert_int_equal(m.turns, 4);
}

void test_the_opposite_build_too(void**) {
    Build b;
    b.yaw_deg = -4.0;
    b.cam_x = -0.02;
    b.cam_y = 0.015;
    b.delay_s = -0.008;
    b.gyro_scale = -0.015;
    MountCalibration m;
    std::string why;
    assert_true(run(b, m, why));
    assert_true(std::fabs(m.yaw_deg.value - b.yaw_deg) < 0.05);
    assert_true(std::fabs(m.offset_x_m.value - b.cam_x) < 3e-4);
    assert_true(std::fabs(m.offset_y_m.value - b.cam_y) < 3e-4);
    assert_true(std::fabs(m.time_offset_ms.value - 1e3 * b.delay_s) < 0.5);
    assert_true(std::fabs(m.gyro_scale.value - b.gyro_scale) < 0.002);
}

void test_too_short_is_refused(void**) {
    Build b;
    b.legs = 1;
    b.leg_m = 0.03;
    b.turn_deg = 20;
    MountCalibration m;
    std::string why;
    assert_false(run(b, m, why));
    assert_non_null(std::strstr(why.c_str(), "too short"));
}

void test_no_straight_driving_is_refused(void**) {
    Build b;
    b.leg_m = 0;
    b.legs = 6;
    MountCalibration m;
    std::string why;
    assert_false(run(b, m, why));
    assert_non_null(std::strstr(why.c_str(), "no straight segment"));
}

void test_too_little_rotation_is_refused(void**) {
    Build b;
    b.turn_deg = 30;
    MountCalibration m;
    std::string why;
    assert_false(run(b, m, why));
    assert_non_null(std::strstr(why.c_str(), "too little rotation"));
}

void test_no_gyro_is_refused(void**) {
    std::vector<TrackPoint> track;
    std::vector<GyroPoint> gyro;
    synthesize(Build{}, track, gyro);
    gyro.clear();
    MountCalibration m;
    std::string why;
    assert_false(calibrate_mount(track, gyro, MountCalibrationParams{}, m, why));
    assert_non_null(std::strstr(why.c_str(), "gyro"));
}

// mav0/imu0/data.csv with every timestamp `ns` later.
void delay_imu(const std::string& root, long long ns) {
    const std::string path = root + "/mav0/imu0/data.csv";
    std::istringstream in(test::read_file(path));
    std::string line, out;
    while (std::getline(in, line)) {
        if (!line.empty() && line[0] != '#') {
            const size_t comma = line.find(',');
            line =
                std::to_string(std::atoll(line.substr(0, comma).c_str()) + ns) + line.substr(comma);
        }
        out += line + "\n";
    }
    test::write_file(path, out);
}

hal::TumPose replay_end(const std::string& root, const std::string& tum, double offset_ms) {
    Config cfg;
    cfg.imu.calibration_samples = 20;
    cfg.scheduler.lock_memory = false;
    cfg.fusion.mode = "gyro";  // the heading from the gyro alone: its timing shows in full
    cfg.imu.time_offset_ms = offset_ms;
    ReplayOptions o;
    o.dataset = root;
    o.trajectory = tum;
    o.quiet = true;
    ReplaySummary sum;
    assert_int_equal(run_replay(o, cfg, sum), 0);
    std::vector<hal::TumPose> poses;
    std::string error;
    assert_true(hal::read_tum(tum, poses, error));
    assert_true(poses.size() > 100);
    return poses.back();
}

void test_a_late_imu_with_its_offset_replays_as_one_on_time(void**) {
    test::TempDir on_time, late;
    test::DriveSpec d;
    d.duration_s = 1.5;
    d.yaw_rate = 0.6;
    test::write_dataset(on_time.path(), d);
    test::write_dataset(late.path(), d);
    delay_imu(late.path(), 30000000);  // 30 ms
    const hal::TumPose a = replay_end(on_time.path(), on_time.file("a.tum"), 0);
    const hal::TumPose b = replay_end(late.path(), late.file("b.tum"), 30);
    const hal::TumPose c = replay_end(late.path(), late.file("c.tum"), 0);
    const double yaw_b = std::fabs(std::remainder(b.yaw - a.yaw, 2 * M_PI)) / kDeg;
    const double yaw_c = std::fabs(std::remainder(c.yaw - a.yaw, 2 * M_PI)) / kDeg;
    std::printf("# end yaw against the IMU on time: told %.4f deg, not told %.4f deg\n", yaw_b,
                yaw_c);
    assert_true(yaw_b < 0.02);
    assert_true(std::hypot(b.x - a.x, b.y - a.y) < 2e-5);
    assert_true(yaw_c > 0.5);  // 30 ms of 34 deg/s: 1 deg behind
}

// Starts and stops, 0 -> 0.05 m/s at 0.15 m/s^2, 2 s cruising: vision
// reads `vision_scale` times the true distance, the accelerometer a biased,
// noisy specific force.
ScaleCheck drive_starts(double vision_scale, int starts) {
    ScaleCheck check;
    std::mt19937 rng(11);
    std::normal_distribution<double> n(0.0, 1.0);
    const double dt = 1e-3, a = 0.15, vmax = 0.05;
    double t = 0, v = 0, va = 0, next_frame = 0, x_frame = 0, x = 0;
    for (int k = 0; k < starts; ++k) {
        for (int phase = 0; phase < 4; ++phase) {
            const double acc = phase == 0 ? a : phase == 2 ? -a : 0.0;
            const double T = phase % 2 == 0 ? vmax / a : 2.0;
            for (double e = 0; e < T; e += dt, t += dt) {
                v += acc * dt;
                x += v * dt;
                if (std::fmod(t, 0.01) < dt)  // the accelerometer at 100 Hz
                    va += (acc + 0.01 + 0.03 * n(rng)) * 0.01;
                if (t >= next_frame) {
                    check.add(t, vision_scale * (x - x_frame) + 2e-5 * n(rng), va);
                    x_frame = x;
                    next_frame += 1.0 / 90;
                }
            }
        }
    }
    return check;
}

void test_the_accelerometer_catches_a_wrong_height(void**) {
    const ScaleCheck wrong = drive_starts(1.05, 40);  // the height set 5 % high
    std::printf("# 5 %% high: ratio %.4f +- %.4f\n", wrong.ratio(), wrong.sd());
    assert_true(wrong.judged());
    assert_true(wrong.off());
    assert_true(std::fabs(wrong.ratio() - 1.05) < 0.02);
    const ScaleCheck right = drive_starts(1.01, 40);
    std::printf("# 1 %% high: ratio %.4f +- %.4f\n", right.ratio(), right.sd());
    assert_true(right.judged());
    assert_false(right.off());
    const ScaleCheck few = drive_starts(1.10, 2);  // too little acceleration: no verdict
    assert_false(few.judged());
    assert_false(few.off());
}

void test_calibrate_refuses_a_short_recording(void**) {
    test::TempDir dir;
    test::DriveSpec d;  // one second: too short for any of it
    test::write_dataset(dir.path(), d);
    const test::CommandResult r = test::run_suelo("calibrate " + dir.path());
    assert_int_equal(r.exit_code, 1);
    assert_true(test::contains(r.output, "recording too short"));
    assert_true(test::contains(r.output, "straight legs, turns in place"));
    const test::CommandResult bad = test::run_suelo("calibrate " + dir.path() + " --distance x");
    assert_int_equal(bad.exit_code, 2);
    assert_true(test::contains(bad.output, "--distance 'x' is not metres"));
}

}  // namespace

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_a_known_build_is_found),
        cmocka_unit_test(test_the_opposite_build_too),
        cmocka_unit_test(test_too_short_is_refused),
        cmocka_unit_test(test_no_straight_driving_is_refused),
        cmocka_unit_test(test_too_little_rotation_is_refused),
        cmocka_unit_test(test_no_gyro_is_refused),
        cmocka_unit_test(test_a_late_imu_with_its_offset_replays_as_one_on_time),
        cmocka_unit_test(test_the_accelerometer_catches_a_wrong_height),
        cmocka_unit_test(test_calibrate_refuses_a_short_recording),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
