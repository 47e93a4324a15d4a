// Fusion on synthetic IMU streams with known truth: calibration at rest and
// its refusal when moving, zero-rate updates, constant turns, tilt, and the
// gyro/vision heading fusion.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>

#include "fusion/frame_step.h"
#include "fusion/gyro_integrator.h"
#include "fusion/gyro_scale.h"
#include "fusion/heading_filter.h"
#include "fusion/heading_fusion.h"
#include "fusion/mag_calibration.h"
#include "fusion/mahony_ahrs.h"
#include "fusion/planar_pose.h"
#include "fusion/thesis_attitude.h"
#include "tests/support/cmocka.h"

using namespace suelo;
using namespace suelo::fusion;

namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr TimeNs kStep = 10 * kNsPerMs;  // 100 Hz

// A gyro like the L3GD20H at 2000 dps: bias, white noise, 70 mdps steps.
struct GyroModel {
    double bias[3] = {0.9 * kDeg, -1.4 * kDeg, 1.7 * kDeg};
    std::mt19937 rng{7};
    std::normal_distribution<double> noise{0.0, 0.08 * kDeg};
    void read(const double truth[3], double out[3]) {
        for (int i = 0; i < 3; ++i) {
            const double v = truth[i] + bias[i] + noise(rng);
            out[i] = std::round(v / (0.07 * kDeg)) * (0.07 * kDeg);
        }
    }
};

}  // namespace

static void test_still_robot_bias_and_no_heading_drift(void**) {
    GyroIntegrator gi(200, 1.0);
    GyroModel g;
    const double zero[3] = {0, 0, 0}, acc[3] = {0, 0, 9.80665};
    double r[3];
    TimeNs t = 0;
    for (int k = 0; k < 200; ++k, t += kStep) {
        g.read(zero, r);
        gi.add(t, r, acc);
    }
    assert_true(gi.calibrated());
    for (int i = 0; i < 3; ++i)
        assert_true(std::fabs(gi.bias()[i] - g.bias[i]) < 0.02 * kDeg);
    BodyAngles a0, a1;
    a0 = gi.angles();                             // the newest sample's
    for (int k = 0; k < 6000; ++k, t += kStep) {  // one minute standing still
        g.read(zero, r);
        gi.add(t, r, acc);
    }
    a1 = gi.angles();
    // Target: under 0.5 deg per minute at rest after calibration.
    assert_true(std::fabs(a1.z - a0.z) < 0.5 * kDeg);
    assert_true(gi.zero_rate_updates() > 100);
    assert_true(gi.still());
}

// At 10 kHz the calibration window is the same time as at 100 Hz (200
// samples then, 1.8 s at least now), not 2 ms: a count of samples alone
// calibrated a fast IMU on its first two milliseconds.
static void test_calibration_window_is_a_time_not_a_count(void**) {
    GyroIntegrator gi(200, 1.0);
    const double rate[3] = {0.001, 0.002, 0.003}, acc[3] = {0, 0, 9.80665};
    constexpr TimeNs kFast = 100000;  // 10 kHz
    TimeNs t = 0;
    for (int k = 0; k < 17000; ++k, t += kFast)  // 1.7 s
        gi.add(t, rate, acc);
    assert_false(gi.calibrated());
    for (int k = 0; k < 1000; ++k, t += kFast)  // 1.8 s
        gi.add(t, rate, acc);
    assert_true(gi.calibrated());
    assert_true(std::fabs(gi.bias()[2] - 0.003) < 1e-12);
}

// The angle history spans time, not samples: at 10 kHz a frame 0.5 s back
// is still read between its neighbours (256 samples were 25 ms), and the
// newest sample is always the newest entry.
static void test_angle_history_spans_a_second_at_any_rate(void**) {
    AngleHistory h;
    constexpr TimeNs kFast = 100000;  // 10 kHz
    for (TimeNs t = 0; t <= 2 * kNsPerSec; t += kFast) {
        BodyAngles a;
        a.z = 1e-9 * static_cast<double>(t);  // 1 rad/s
        h.push(t, a);
    }
    assert_int_equal(h.newest_time(), 2 * kNsPerSec);
    BodyAngles out;
    assert_true(h.at(1500 * kNsPerMs + 250000, out));  // 0.5 s back, between entries
    assert_true(std::fabs(out.z - 1.50025) < 1e-9);
    assert_true(h.at(1100 * kNsPerMs, out));
    assert_true(std::fabs(out.z - 1.1) < 1e-9);
    assert_false(h.push(kNsPerSec, out));  // out of order
}

static void test_calibration_refused_while_moving(void**) {
    GyroIntegrator gi(100, 1.0);
    GyroModel g;
    double r[3];
    const double acc[3] = {0, 0, 9.80665};
    TimeNs t = 0;
    for (int k = 0; k < 100; ++k, t += kStep) {  // someone is turning the robot
        const double truth[3] = {0, 0, 20 * kDeg * std::sin(k * 0.2)};
        g.read(truth, r);
        gi.add(t, r, acc);
    }
    assert_false(gi.calibrated());
    assert_int_equal(gi.calibration_refusals(), 1);
    assert_non_null(std::strstr(gi.last_refusal(), "gyro z varies"));
    const double zero[3] = {0, 0, 0};
    for (int k = 0; k < 100; ++k, t += kStep) {  // now put down
        g.read(zero, r);
        gi.add(t, r, acc);
    }
    assert_true(gi.calibrated());
    assert_true(std::fabs(gi.bias()[2] - g.bias[2]) < 0.03 * kDeg);
}

static void test_constant_turn_integrates_to_the_angle(void**) {
    GyroIntegrator gi(100, 1.0);
    GyroModel g;
    double r[3];
    const double acc[3] = {0, 0, 9.80665}, zero[3] = {0, 0, 0};
    TimeNs t = 0;
    for (int k = 0; k < 100; ++k, t += kStep) {
        g.read(zero, r);
        gi.add(t, r, acc);
    }
    BodyAngles a0, a1;
    a0 = gi.angles();
    const double turn[3] = {0, 0, 30 * kDeg};
    AngleHistory h;                              // as the pipeline's frame loop keeps them
    for (int k = 0; k < 300; ++k, t += kStep) {  // 3 s at 30 deg/s
        g.read(turn, r);
        gi.add(t, r, acc);
        h.push(gi.last_time(), gi.angles());
    }
    a1 = gi.angles();
    assert_true(std::fabs((a1.z - a0.z) - 90 * kDeg) < 0.3 * kDeg);
    assert_false(gi.still());
    // Reading between two samples interpolates.
    BodyAngles mid;
    assert_true(h.at(t - kStep - kStep / 2, mid));
    assert_true(std::fabs((a1.z - mid.z) - 0.15 * kDeg) < 0.02 * kDeg);
}

static void test_tilt_follows_accelerometer_without_drift(void**) {
    GyroIntegrator gi(100, 0.5);
    double r[3] = {0, 0, 0};
    const double level[3] = {0, 0, 9.80665};
    TimeNs t = 0;
    for (int k = 0; k < 100; ++k, t += kStep)
        gi.add(t, r, level);
    // Pitched 5 degrees nose down, held: the accelerometer sees gravity tilt.
    const double p = 5 * kDeg;
    const double pitched[3] = {-9.80665 * std::sin(p), 0, 9.80665 * std::cos(p)};
    r[1] = 0.01 * kDeg;  // and a small uncorrected gyro offset that must not drift it away
    for (int k = 0; k < 500; ++k, t += kStep)
        gi.add(t, r, pitched);
    const BodyAngles a = gi.angles();
    assert_true(std::fabs(a.y - p) < 0.1 * kDeg);
    assert_true(std::fabs(a.x) < 0.01 * kDeg);
}

static void test_heading_fusion_tracks_gyro_bias_against_vision(void**) {
    HeadingFusionParams hp;
    hp.vision_weight = 0.6;
    hp.bias_time_constant_s = 3.0;
    HeadingFusion hf(hp);
    std::mt19937 rng(3);
    // Keyframe VO errors are small and correlated; 0.002 deg a frame is what
    // the shared presets show (0.01-0.3 deg after a circuit, vision only).
    std::normal_distribution<double> vis_noise(0.0, 0.002 * kDeg);
    const double dt = 1.0 / 90, bias = 0.1 * kDeg;  // residual gyro bias after calibration
    double truth = 0, fused = 0, gyro_only = 0;
    for (int k = 0; k < 90 * 60; ++k) {  // a minute of driving in circles
        const double rate = 20 * kDeg * std::sin(k * dt * 0.5);
        const double d = rate * dt;
        truth += d;
        const double g = d + bias * dt;
        gyro_only += g;
        fused += hf.step(dt, true, g, true, d + vis_noise(rng));
    }
    assert_true(std::fabs(gyro_only - truth) > 5 * kDeg);  // the bias alone: 6 deg
    std::printf("# fused heading error %.3f deg, bias %.4f deg/s (true %.4f)\n",
                (fused - truth) / kDeg, hf.bias() / kDeg, bias / kDeg);
    assert_true(std::fabs(fused - truth) < 0.5 * kDeg);
    assert_true(std::fabs(hf.bias() - bias) < 0.02 * kDeg);
    // Without vision, the corrected gyro goes on alone.
    const double before = fused;
    fused += hf.step(dt, true, bias * dt, false, 0.0);
    assert_true(std::fabs(fused - before) < 0.01 * kDeg * dt);
}

// fusion/heading_filter.h: vision measures against keyframes (one every 10
// frames here), each frame's rotation from its keyframe with its own
// error; the gyro's bias wanders. The filter's heading follows vision
// across keyframes, the gyro within them, and learns the bias (printed
// beside it: the frame-by-frame blend over the same increments).
static void test_heading_filter_follows_keyframes_and_learns_the_bias(void**) {
    HeadingFilter filter;
    HeadingFusion blend{HeadingFusionParams{}};
    std::mt19937 rng(5);
    std::normal_distribution<double> vis_noise(0.0, 0.02 * kDeg), walk(0.0, 0.002 * kDeg);
    const double dt = 1.0 / 90;
    double truth = 0, filtered = 0, blended = 0, gyro_only = 0, bias = 0.1 * kDeg;
    double key_truth = 0, prev_key_yaw = 0;
    uint64_t key = 0;
    for (int k = 0; k < 90 * 60; ++k) {  // a minute of driving in circles
        if (k % 10 == 0) {               // the previous frame becomes the keyframe
            ++key;
            key_truth = truth;
            prev_key_yaw = 0;
        }
        filter.keyframe(key);
        const double d = 20 * kDeg * std::sin(k * dt * 0.5) * dt;
        truth += d;
        bias += walk(rng);
        const double g = d + bias * dt;
        gyro_only += g;
        const double key_yaw = truth - key_truth + vis_noise(rng);
        const double increment = k % 10 == 0 ? key_yaw : key_yaw - prev_key_yaw;
        prev_key_yaw = key_yaw;
        filtered += filter.step(dt, g, true, key_yaw, 0.02 * kDeg * 0.02 * kDeg);
        blended += blend.step(dt, true, g, true, increment);
    }
    std::printf(
        "# heading error: filter %.3f deg, blend %.3f deg, gyro %.3f deg; bias %.4f "
        "deg/s (true %.4f)\n",
        (filtered - truth) / kDeg, (blended - truth) / kDeg, (gyro_only - truth) / kDeg,
        filter.bias() / kDeg, bias / kDeg);
    assert_true(std::fabs(gyro_only - truth) > 3 * kDeg);
    // Within three of its own sigmas (0.24 deg here: the keyframes' chain),
    // a tenth of the gyro's drift.
    assert_true(filter.yaw_sigma() < 0.3 * kDeg);
    assert_true(std::fabs(filtered - truth) < 3 * filter.yaw_sigma());
    assert_true(std::fabs(filtered - truth) < 0.1 * std::fabs(gyro_only - truth));
    assert_true(std::fabs(filter.bias() - bias) < 0.05 * kDeg);
    // Without vision the gyro goes on alone, less the bias learned.
    const double before = filtered;
    filtered += filter.step(dt, bias * dt, false, 0.0, 0.0);
    assert_true(std::fabs(filtered - before) < 0.05 * kDeg * dt);
}

static void test_planar_pose_composition(void**) {
    PlanarPose p;
    p.start(0);
    // A square of 10 cm sides, turning left 90 degrees at each corner.
    for (int side = 0; side < 4; ++side) {
        for (int k = 0; k < 10; ++k)
            p.apply((side * 10 + k + 1) * 1000, 0.01, 0.0, 0.0, 20, true);
        p.apply((side * 10 + 10) * 1000 + 1, 0.0, 0.0, M_PI / 2, 20, true);
    }
    assert_true(std::fabs(p.pose().x) < 1e-12 && std::fabs(p.pose().y) < 1e-12);
    assert_true(std::fabs(std::remainder(p.pose().yaw, 2 * M_PI)) < 1e-12);
    const double qn = p.pose().qz * p.pose().qz + p.pose().qw * p.pose().qw;
    assert_true(std::fabs(qn - 1.0) < 1e-12);
    p.apply(99999, 0, 0, 0, 0, false);
    assert_int_equal(p.invalid_increments(), 1);
    // With tilt: the quaternion is Rz(yaw) Ry(pitch) Rx(roll); yaw read back
    // from it is unchanged by small roll and pitch.
    p.apply(100000, 0, 0, 0.3, 20, true);
    p.set_tilt(0.02, -0.01);
    const auto& q = p.pose();
    const double yaw =
        std::atan2(2 * (q.qw * q.qz + q.qx * q.qy), 1 - 2 * (q.qy * q.qy + q.qz * q.qz));
    const double pitch = std::asin(2 * (q.qw * q.qy - q.qz * q.qx));
    const double roll =
        std::atan2(2 * (q.qw * q.qx + q.qy * q.qz), 1 - 2 * (q.qx * q.qx + q.qy * q.qy));
    assert_true(std::fabs(std::remainder(yaw - 0.3, 2 * M_PI)) < 1e-12);
    assert_true(std::fabs(pitch + 0.01) < 1e-12);
    assert_true(std::fabs(roll - 0.02) < 1e-12);
}

static void test_planar_pose_velocity(void**) {
    // Heading 90 deg (world +y), 1 mm forward and 0.2 deg left every 10 ms:
    // 0.1 m/s along +y, 20 deg/s, in the world frame.
    PlanarPose p;
    p.start(0);
    assert_true(std::isnan(p.pose().vx));
    p.apply(1, 0, 0, M_PI / 2, 20, true);  // turned in place, 1 ns after the start
    for (int k = 1; k <= 30; ++k)
        p.apply(1 + k * 10 * kNsPerMs, 0.001, 0.0, 0.2 * kDeg, 20, true);
    assert_float_equal(p.pose().vy, 0.1, 0.005);  // the heading moves on 6 deg
    assert_true(std::fabs(p.pose().vx) < 0.01);
    assert_float_equal(p.pose().yaw_rate, 20 * kDeg, 0.2 * kDeg);
    // A bridged frame keeps a velocity; a lost one has none; the next
    // measured frame starts again from its own.
    p.apply(1 + 31 * 10 * kNsPerMs, 0.001, 0.0, 0.0, 0, false, kPosePredicted);
    assert_false(std::isnan(p.pose().vx));
    p.apply(1 + 32 * 10 * kNsPerMs, 0.0, 0.0, 0.0, 0, false, kPoseLost);
    assert_true(std::isnan(p.pose().vx) && std::isnan(p.pose().yaw_rate));
    p.apply(1 + 33 * 10 * kNsPerMs, 0.002, 0.0, 0.0, 20, true);
    assert_float_equal(std::hypot(p.pose().vx, p.pose().vy), 0.2, 1e-9);  // 2 mm in 10 ms
}

static void test_thesis_chain_heading_and_tilt_compensation(void**) {
    ThesisParams tp;  // Table 5.1 values
    ThesisAttitude th(tp, 10);
    const double N = 0.27, D = -0.29;  // earth field in the world frame, gauss
    TimeNs t = 0;
    double yaw = 0.0;
    const double rate = 20 * kDeg;
    // Body-frame field for yaw psi, pitch p (nose down): m_b = (Rz Ry)^T (N, 0, D).
    auto field = [&](double psi, double p, double out[3]) {
        const double x = std::cos(psi) * N, y = -std::sin(psi) * N, z = D;  // Rz^T
        out[0] = std::cos(p) * x - std::sin(p) * z;                         // Ry^T
        out[1] = y;
        out[2] = std::sin(p) * x + std::cos(p) * z;
    };
    for (int k = 0; k < 600; ++k, t += kStep) {
        const bool turning = k >= 100 && k < 550;  // 4.5 s at 20 deg/s = 90 deg
        if (turning) yaw += rate * 0.01;
        ImuSample s;
        s.t = t;
        s.gyro[2] = turning ? rate : 0.0;
        s.accel[2] = 9.80665;
        th.add_imu(s);
        MagSample m;
        m.t = t;
        field(yaw, 0.0, m.field);
        th.add_mag(m);
        if (k % 10 == 9) th.tick(t);
    }
    assert_true(th.started());
    assert_true(std::fabs(th.attitude().yaw - 90 * kDeg) < 1.0 * kDeg);
    // Pitched 10 degrees at heading 30: tilt compensation keeps the heading.
    ThesisAttitude tilted(tp, 10);
    const double p = 10 * kDeg;
    for (int k = 0; k < 300; ++k, t += kStep) {
        ImuSample s;
        s.t = t;
        s.accel[0] = -9.80665 * std::sin(p);
        s.accel[2] = 9.80665 * std::cos(p);
        MagSample m;
        m.t = t;
        field(k < 20 ? 0.0 : 30 * kDeg, k < 20 ? 0.0 : p, m.field);
        if (k < 20) {
            s.accel[0] = 0;
            s.accel[2] = 9.80665;
        }
        tilted.add_imu(s);
        tilted.add_mag(m);
        if (k % 10 == 9) tilted.tick(t);
    }
    assert_true(std::fabs(tilted.attitude().yaw - 30 * kDeg) < 0.5 * kDeg);
    assert_true(std::fabs(tilted.attitude().pitch - p) < 0.5 * kDeg);
}

static void test_mag_hard_iron_from_a_turn(void**) {
    MagCalibration cal;
    const double off[3] = {0.05, -0.07, 0.02};
    for (int k = 0; k < 360; ++k) {
        const double a = k * kDeg;
        const double f[3] = {0.27 * std::cos(a) + off[0], -0.27 * std::sin(a) + off[1],
                             -0.29 + off[2]};
        cal.add(f);
    }
    double o[3];
    std::string why;
    assert_true(cal.solve(o, why));
    assert_true(std::fabs(o[0] - 0.05) < 1e-3 && std::fabs(o[1] + 0.07) < 1e-3);
    assert_true(o[2] == 0.0);  // not observable from a turn in place
    MagCalibration half;
    for (int k = 0; k < 40; ++k) {
        const double f[3] = {0.27, 0.001 * k, -0.29};
        half.add(f);
    }
    assert_false(half.solve(o, why));
    assert_non_null(std::strstr(why.c_str(), "turn the robot a full circle"));
}

namespace {

// Body-frame vectors for a robot at yaw psi, pitch p, roll r (R = Rz Ry Rx):
// v_b = R^T v_w.
void to_body(double psi, double p, double r, const double w[3], double out[3]) {
    const double cy = std::cos(psi), sy = std::sin(psi), cp = std::cos(p), sp = std::sin(p);
    const double cr = std::cos(r), sr = std::sin(r);
    const double a0 = cy * w[0] + sy * w[1], a1 = -sy * w[0] + cy * w[1], a2 = w[2];  // Rz^T
    const double b0 = cp * a0 - sp * a2, b1 = a1, b2 = sp * a0 + cp * a2;             // Ry^T
    out[0] = b0;
    out[1] = cr * b1 + sr * b2;  // Rx^T
    out[2] = -sr * b1 + cr * b2;
}

const double kUp[3] = {0, 0, 9.80665};
const double kEarth[3] = {0.27, 0.0, -0.29};

}  // namespace

static void test_ahrs_tilt_turn_and_bias(void**) {
    MahonyAhrs ahrs;
    double acc[3], mag[3];
    const double p = 4 * kDeg, r = -3 * kDeg;
    to_body(0, p, r, kUp, acc);
    to_body(0, p, r, kEarth, mag);
    const double bias0[3] = {0, 0, 0};
    ahrs.init(acc, mag, bias0);
    assert_true(std::fabs(ahrs.pitch() - p) < 1e-9 && std::fabs(ahrs.roll() - r) < 1e-9);
    // A gyro bias the calibration missed (0.5 deg/s on z), turning at 30 deg/s.
    double yaw = 0;
    const double dt = 0.01, rate = 30 * kDeg, bias_z = 0.5 * kDeg;
    for (int k = 0; k < 3000; ++k) {
        const bool turning = (k / 500) % 2 == 0;
        if (turning) yaw += rate * dt;
        // Body rate for a pure world-z rotation with this tilt: R^T (0, 0, w).
        const double wz[3] = {0, 0, turning ? rate : 0.0};
        double g[3];
        to_body(yaw, p, r, wz, g);
        g[2] += bias_z;
        to_body(yaw, p, r, kUp, acc);
        to_body(yaw, p, r, kEarth, mag);
        ahrs.update(dt, g, acc, mag, false);
    }
    const double err = std::remainder(ahrs.yaw() - yaw, 2 * M_PI);
    assert_true(std::fabs(err) < 1.0 * kDeg);
    assert_true(std::fabs(ahrs.pitch() - p) < 0.3 * kDeg);
    assert_true(std::fabs(ahrs.roll() - r) < 0.3 * kDeg);
    assert_true(std::fabs(ahrs.bias()[2] - bias_z * std::cos(p) * std::cos(r)) < 0.2 * kDeg);
    assert_true(ahrs.mag_used() > 2900);
}

static void test_ahrs_ignores_a_disturbed_magnetometer(void**) {
    MahonyAhrs ahrs;
    double acc[3], mag[3];
    to_body(0, 0, 0, kUp, acc);
    to_body(0, 0, 0, kEarth, mag);
    const double bias0[3] = {0, 0, 0};
    ahrs.init(acc, mag, bias0);
    const double zero[3] = {0, 0, 0};
    for (int k = 0; k < 1000; ++k) {
        // The motors add 0.1 gauss sideways: norm and inclination move away.
        double m[3] = {mag[0] + 0.05, mag[1] + 0.1, mag[2] + 0.08};
        ahrs.update(0.01, zero, acc, m, false);
    }
    assert_true(ahrs.mag_rejected() == 1000);
    assert_true(std::fabs(ahrs.yaw()) < 0.01 * kDeg);  // not pulled towards the fake north
}

// A knock beyond the gyro's range: the clipped rate leaves the attitude
// behind the truth, and gravity, which sees the truth, pulls it back. While
// the gyro is clipped that pull is no bias of the gyro's: the bias must not
// learn from it (mahony_ahrs.cpp's `else if (!sat)`; without that line the
// bias moves here during the knock and the test fails).
static void test_ahrs_saturated_gyro_is_counted_and_recovered(void**) {
    MahonyAhrs ahrs;
    double acc[3], mag[3];
    to_body(0, 0, 0, kUp, acc);
    to_body(0, 0, 0, kEarth, mag);
    const double bias0[3] = {0, 0, 0};
    ahrs.init(acc, mag, bias0);
    // 3000 deg/s about x for 20 ms, clipped at 2000 by the sensor: the robot
    // tips 60 deg, the gyro says 40; the accelerometer sees the 60.
    double truth_roll = 0;
    for (int k = 0; k < 2; ++k) {
        truth_roll += 3000 * kDeg * 0.01;
        const double g[3] = {2000 * kDeg, 0, 0};
        to_body(0, 0, truth_roll, kUp, acc);
        to_body(0, 0, truth_roll, kEarth, mag);
        ahrs.update(0.01, g, acc, mag, false);
    }
    assert_int_equal(ahrs.saturated(), 2);
    assert_true(std::fabs(ahrs.roll() - truth_roll) > 15 * kDeg);  // left behind
    for (int i = 0; i < 3; ++i)
        assert_true(ahrs.bias()[i] == 0.0);  // learned nothing from the clipped samples
    // Gravity and the magnetometer bring the attitude back (and unwind what
    // the bias took from that pull meanwhile: the PI loop's slow mode is 9 s).
    const double zero[3] = {0, 0, 0};
    for (int k = 0; k < 6000; ++k)
        ahrs.update(0.01, zero, acc, mag, false);
    std::printf("# after the knock: roll %.3f deg (truth %.1f), bias x %.4f deg/s\n",
                ahrs.roll() / kDeg, truth_roll / kDeg, ahrs.bias()[0] / kDeg);
    assert_int_equal(ahrs.saturated(), 2);
    assert_true(std::fabs(ahrs.roll() - truth_roll) < 0.2 * kDeg);
}

static void test_ahrs_zero_rate_update_at_rest(void**) {
    MahonyAhrs ahrs;
    double acc[3];
    to_body(0, 0, 0, kUp, acc);
    const double bias0[3] = {0, 0, 0};
    ahrs.init(acc, nullptr, bias0);
    const double g[3] = {0, 0, 0.8 * kDeg};  // a bias the calibration did not see
    for (int k = 0; k < 6000; ++k)
        ahrs.update(0.01, g, acc, nullptr, true);
    assert_true(std::fabs(ahrs.yaw()) < 0.5 * kDeg);  // held: under 0.5 deg in a minute
    assert_true(std::fabs(ahrs.bias()[2] - 0.8 * kDeg) < 0.01 * kDeg);
}

// A frame measured across a camera stall: the fused heading takes the
// gyro's rotation over the gap, not a weak wide-search match's (issue
// 12.4); a well-supported one, and an ordinary frame, blend in vision's.
static void test_heading_over_a_gap_is_the_gyro(void**) {
    fusion::FrameStepParams p;
    fusion::HeadingFusion heading{fusion::HeadingFusionParams{}};
    fusion::InertialStep imu;
    imu.dt = 0.3;
    imu.gyro_dyaw = 0.15;  // 8.6 deg over the gap
    fusion::VisionStep v;
    v.valid = true;
    v.after_gap = true;
    v.dyaw = 0.16;  // the wide search's reading, off by 0.6 deg
    const fusion::FrameStep gap = fusion::frame_step(p, heading, v, imu);
    assert_true(std::fabs(gap.dyaw - 0.15) < 1e-12);
    assert_true(heading.bias() == 0.0);  // nor does it teach the bias anything
    // A match across the gap that kept most of its patches counts as any.
    fusion::HeadingFusion h2{fusion::HeadingFusionParams{}};
    v.gap_supported = true;
    const fusion::FrameStep supported = fusion::frame_step(p, h2, v, imu);
    assert_float_equal(supported.dyaw, 0.4 * 0.15 + 0.6 * 0.16, 1e-12);
    v.gap_supported = false;
    v.after_gap = false;
    imu.dt = 1.0 / 90;
    imu.gyro_dyaw = 0.005;
    v.dyaw = 0.006;
    const fusion::FrameStep normal = fusion::frame_step(p, heading, v, imu);
    assert_true(normal.dyaw > 0.0052 && normal.dyaw < 0.006);  // 0.6 of vision's, 0.4 of the gyro's
}

// In a turn vision reads 2 % less than a bias-free gyro: the blended
// heading's bias absorbs part of it, but a gap in the turn is bridged with
// the bias learned driving straight (here none), not with that; what the
// turn teaches is the gyro's scale, which the gap's rotation is corrected by.
static void test_a_gap_in_a_turn_takes_no_turn_bias(void**) {
    fusion::HeadingFusion heading{fusion::HeadingFusionParams{}};
    const double dt = 1.0 / 90, rate = 45 * kDeg;
    for (int k = 0; k < 900; ++k)  // 10 s straight, no bias
        heading.step(dt, true, 0.0, true, 0.0);
    for (int k = 0; k < 180; ++k)  // 2 s of turning
        heading.step(dt, true, rate * dt, true, 0.98 * rate * dt);
    assert_true(heading.bias() > 0.1 * kDeg);  // 0.9 deg/s of discrepancy, partly learned
    assert_true(std::fabs(heading.straight_bias()) < 1e-9);
    // 2 s of turning against 10 s straight and the prior: most of the 2 %.
    assert_true(heading.gyro_scale() > 0.015 && heading.gyro_scale() < 0.02);
    const double gap = heading.step(0.25, true, rate * 0.25, false, 0.0);
    assert_float_equal(gap, rate * 0.25 * (1.0 - heading.gyro_scale()), 1e-12);
    // Without the scale estimate, the gap is the gyro's reading.
    fusion::HeadingFusionParams off;
    off.estimate_scale = false;
    fusion::HeadingFusion plain{off};
    for (int k = 0; k < 180; ++k)
        plain.step(dt, true, rate * dt, true, 0.98 * rate * dt);
    assert_true(plain.gyro_scale() == 0.0);
    assert_float_equal(plain.step(0.25, true, rate * 0.25, false, 0.0), rate * 0.25, 1e-12);
}

// A gyro reading 3 % high with a bias and noise, its samples (95 Hz) landing
// zero, one or two to a camera frame (90 Hz): turning left and right for
// two minutes against noisy vision, the fit finds s' = 0.03 / 1.03 (less
// the two standard errors it is shrunk by: a few tenths of a percent).
static void test_gyro_scale_learned_from_turns(void**) {
    fusion::GyroScale scale;
    std::mt19937 rng(11);
    std::normal_distribution<double> vis_noise(0.0, 0.01 * kDeg), gyro_noise(0.0, 0.06 * kDeg);
    const double dt = 1.0 / 90, sample = 1.0 / 95, bias = 0.5 * kDeg;
    double t = 0, next_sample = 0, held = 0;  // the integrator's angle at the newest sample
    double prev_held = 0;
    for (int k = 0; k < 90 * 120; ++k, t += dt) {
        auto truth_angle = [](double at) {  // 4 s of turning at 60 deg/s, 4 s straight
            const double period = 8.0, turns = std::floor(at / period), in = at - turns * period;
            const double sign = static_cast<int>(turns) % 2 ? -1.0 : 1.0;
            return sign * 60 * kDeg * std::min(in, 4.0) +
                   (static_cast<int>(turns) % 2 ? 240 * kDeg : 0);
        };
        while (next_sample <= t + dt) {
            held = 1.03 * truth_angle(next_sample) + bias * next_sample + gyro_noise(rng);
            next_sample += sample;
        }
        const double g = held - prev_held;
        prev_held = held;
        const double v = truth_angle(t + dt) - truth_angle(t) + vis_noise(rng);
        scale.add(dt, g, v);
    }
    std::printf("# gyro scale learned %.4f (true %.4f)\n", scale.scale(), 0.03 / 1.03);
    assert_true(scale.scale() < 0.03 / 1.03 && scale.scale() > 0.03 / 1.03 - 0.004);
    assert_float_equal(scale.correct(1.03), 1.03 * (1 - scale.scale()), 1e-12);
}

// Driving straight with a gyro bias teaches no scale: the slope needs turns.
static void test_gyro_scale_needs_turns(void**) {
    fusion::GyroScale scale;
    std::mt19937 rng(12);
    // The gyro's noise per frame (0.06 deg/s RMS a sample), vision's.
    std::normal_distribution<double> gyro_noise(0.0, 0.001 * kDeg), vis_noise(0.0, 0.02 * kDeg);
    const double dt = 1.0 / 90;
    for (int k = 0; k < 90 * 60; ++k)
        scale.add(dt, 0.8 * kDeg * dt + gyro_noise(rng), vis_noise(rng));
    assert_true(std::fabs(scale.scale()) < 1e-3);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_still_robot_bias_and_no_heading_drift),
        cmocka_unit_test(test_calibration_window_is_a_time_not_a_count),
        cmocka_unit_test(test_angle_history_spans_a_second_at_any_rate),
        cmocka_unit_test(test_calibration_refused_while_moving),
        cmocka_unit_test(test_constant_turn_integrates_to_the_angle),
        cmocka_unit_test(test_tilt_follows_accelerometer_without_drift),
        cmocka_unit_test(test_heading_fusion_tracks_gyro_bias_against_vision),
        cmocka_unit_test(test_heading_filter_follows_keyframes_and_learns_the_bias),
        cmocka_unit_test(test_planar_pose_composition),
        cmocka_unit_test(test_planar_pose_velocity),
        cmocka_unit_test(test_thesis_chain_heading_and_tilt_compensation),
        cmocka_unit_test(test_mag_hard_iron_from_a_turn),
        cmocka_unit_test(test_ahrs_tilt_turn_and_bias),
        cmocka_unit_test(test_ahrs_ignores_a_disturbed_magnetometer),
        cmocka_unit_test(test_ahrs_saturated_gyro_is_counted_and_recovered),
        cmocka_unit_test(test_ahrs_zero_rate_update_at_rest),
        cmocka_unit_test(test_heading_over_a_gap_is_the_gyro),
        cmocka_unit_test(test_a_gap_in_a_turn_takes_no_turn_bias),
        cmocka_unit_test(test_gyro_scale_learned_from_turns),
        cmocka_unit_test(test_gyro_scale_needs_turns),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
