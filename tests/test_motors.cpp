// L298N motor channels, differential drive (limits, ramps, curvature,
// deadman) and software PWM, on emulated GPIO lines and PWM channels.
#include <cerrno>
#include <cmath>
#include <string>
#include <vector>

#include "drivers/differential_drive.h"
#include "drivers/l298n.h"
#include "drivers/soft_pwm.h"
#include "hal/emu/manual_clock.h"
#include "hal/fake/fake_outputs.h"
#include "tests/support/cmocka.h"

using namespace suelo;
using namespace suelo::drivers;
using namespace suelo::hal;

namespace {

// Lines and a PWM that log every write into one shared journal, to check
// the order of writes across them.
struct Journal {
    std::vector<std::string> events;
};

class LoggedGpio final : public GpioOutput {
  public:
    LoggedGpio(Journal& j, const char* name) : j_(j), name_(name) {}
    int set(bool high) override {
        if (fail_) return fail_;
        high_ = high;
        j_.events.push_back(std::string(name_) + (high ? "=1" : "=0"));
        return 0;
    }
    bool high() const { return high_; }
    int fail_ = 0;

  private:
    Journal& j_;
    const char* name_;
    bool high_ = false;
};

class LoggedPwm final : public Pwm {
  public:
    explicit LoggedPwm(Journal& j) : j_(j) {}
    int set_period_ns(uint32_t p) override {
        const int r = pwm.set_period_ns(p);
        if (r == 0) j_.events.push_back("period=" + std::to_string(p));
        return r;
    }
    int set_duty_ns(uint32_t d) override {
        const int r = pwm.set_duty_ns(d);
        if (r == 0) j_.events.push_back("duty=" + std::to_string(d));
        return r;
    }
    int enable(bool on) override { return pwm.enable(on); }
    FakePwm pwm;

  private:
    Journal& j_;
};

struct MotorRig {
    Journal j;
    LoggedGpio a{j, "a"}, b{j, "b"};
    LoggedPwm en{j};
};

struct DriveRig {
    FakeGpioOutput in1, in2, in3, in4;
    FakePwm ena, enb;
    L298nMotor left{in1, in2, ena, false};
    L298nMotor right{in3, in4, enb, false};
    DriveRig() {
        assert_int_equal(left.init(1000000), 0);
        assert_int_equal(right.init(1000000), 0);
    }
};

}  // namespace

static void test_l298n_directions_and_duty(void**) {
    MotorRig m;
    L298nMotor motor(m.a, m.b, m.en, false);
    assert_int_equal(motor.set(0.5), -EBADF);  // before init
    assert_int_equal(motor.init(50000), 0);    // 20 kHz
    assert_true(m.en.pwm.enabled());
    assert_int_equal(m.en.pwm.period_ns(), 50000);
    assert_false(m.a.high());
    assert_false(m.b.high());
    m.j.events.clear();
    assert_int_equal(motor.set(0.5), 0);
    assert_true(m.a.high());
    assert_false(m.b.high());
    assert_int_equal(m.en.pwm.duty_ns(), 25000);
    // A reversal: the enable drops to 0 before the direction lines change.
    m.j.events.clear();
    assert_int_equal(motor.set(-0.25), 0);
    const std::vector<std::string> want = {"duty=0", "a=0", "b=1", "duty=12500"};
    assert_int_equal(m.j.events.size(), want.size());
    for (size_t i = 0; i < want.size(); ++i)
        assert_string_equal(m.j.events[i].c_str(), want[i].c_str());
    // Same command again: nothing written.
    m.j.events.clear();
    assert_int_equal(motor.set(-0.25), 0);
    assert_int_equal(m.j.events.size(), 0);
    // Clamped, and NaN stops.
    assert_int_equal(motor.set(3.0), 0);
    assert_int_equal(m.en.pwm.duty_ns(), 50000);
    assert_true(motor.duty() == 1.0);
    assert_int_equal(motor.set(NAN), 0);
    assert_int_equal(m.en.pwm.duty_ns(), 0);
    assert_false(m.a.high());
    assert_false(m.b.high());
}

static void test_l298n_inverted_and_faults(void**) {
    MotorRig m;
    L298nMotor motor(m.a, m.b, m.en, /*invert=*/true);
    assert_int_equal(motor.init(1000000), 0);
    assert_int_equal(motor.set(0.3), 0);
    assert_false(m.a.high());  // wired the other way round
    assert_true(m.b.high());
    assert_int_equal(m.en.pwm.duty_ns(), 300000);
    // A direction line that fails: error returned, counted, and the enable
    // is not driven while the direction is unknown.
    m.a.fail_ = -EIO;
    assert_int_equal(motor.set(-0.6), -EIO);  // a reversal writes the lines
    assert_int_equal(motor.faults(), 1);
    assert_int_equal(m.en.pwm.duty_ns(), 0);
    assert_true(motor.duty() == 0.0);
    m.a.fail_ = 0;
    assert_int_equal(motor.set(-0.6), 0);  // rewritten once the line works again
    assert_true(m.a.high());
    assert_false(m.b.high());
    assert_int_equal(m.en.pwm.duty_ns(), 600000);
}

static void test_drive_motions_and_ramps(void**) {
    DriveRig r;
    DriveParams p;  // 0.15 m/s, 90 deg/s, motions at half the limits
    DifferentialDrive drive(r.left, r.right, p);
    TimeNs t = kNsPerSec;
    drive.command(Motion::kForward, t);
    // 0.5 m/s^2 at 50 Hz: +0.01 m/s per update, 0.075 m/s after 8 updates.
    assert_int_equal(drive.update(t), 0);  // first update: no time has passed
    assert_true(drive.status().current.v == 0.0);
    for (int i = 1; i <= 10; ++i) {
        t += 20 * kNsPerMs;
        drive.command(Motion::kForward, t);
        assert_int_equal(drive.update(t), 0);
        const double v = drive.status().current.v;
        assert_float_equal(v, std::min(0.01 * i, 0.075), 1e-12);
    }
    assert_float_equal(r.left.duty(), 0.075 / 0.30, 1e-12);
    assert_float_equal(r.right.duty(), 0.075 / 0.30, 1e-12);
    assert_true(r.in1.high() && !r.in2.high() && r.in3.high() && !r.in4.high());
    // Turn clockwise in place: v ramps down, omega to -45 deg/s; in the end
    // the left wheel runs forward and the right one backward.
    for (int i = 0; i < 50; ++i) {
        t += 20 * kNsPerMs;
        drive.command(Motion::kTurnClockwise, t);
        drive.update(t);
    }
    const DriveStatus s = drive.status();
    assert_float_equal(s.current.v, 0.0, 1e-12);
    assert_float_equal(s.current.omega, -0.785, 1e-12);
    const double wheel = 0.785 * 0.06 / 0.30;
    assert_float_equal(r.left.duty(), wheel, 1e-12);
    assert_float_equal(r.right.duty(), -wheel, 1e-12);
    assert_true(!r.in3.high() && r.in4.high());
}

static void test_drive_limits_keep_curvature(void**) {
    DriveRig r;
    DriveParams p;
    p.max_wheel_speed_mps = 0.10;  // slower wheels than the speed limit allows
    p.accel_mps2 = 100.0;
    p.angular_accel_rps2 = 1000.0;
    DifferentialDrive drive(r.left, r.right, p);
    TimeNs t = kNsPerSec;
    drive.update(t);
    drive.command(DriveCommand{1.0, 1.0}, t);  // beyond both limits
    assert_int_equal(drive.status().limited, 1);
    t += 20 * kNsPerMs;
    drive.update(t);
    const DriveStatus s = drive.status();
    assert_float_equal(s.target.v, 0.15, 1e-12);
    assert_float_equal(s.target.omega, 1.0, 1e-12);
    // Wheels 0.15 -+ 0.06: 0.09 and 0.21 m/s; 0.21 > 0.10, so both scale by
    // 0.10/0.21 and the ratio (the curvature) stays 0.09/0.21.
    assert_float_equal(r.right.duty(), 1.0, 1e-12);
    assert_float_equal(r.left.duty(), 0.09 / 0.21, 1e-12);
}

static void test_deadman_stops_without_commands(void**) {
    DriveRig r;
    DriveParams p;
    p.accel_mps2 = 100.0;
    DifferentialDrive drive(r.left, r.right, p);
    TimeNs t = kNsPerSec;
    drive.update(t);
    drive.command(DriveCommand{0.1, 0.0}, t);
    const TimeNs commanded = t;
    while (t - commanded <= 300 * kNsPerMs) {
        t += 20 * kNsPerMs;
        drive.update(t);
        if (t - commanded <= 300 * kNsPerMs) assert_true(r.left.duty() > 0.3);
    }
    // 320 ms without a command: stopped at once, no ramp.
    assert_true(r.left.duty() == 0.0);
    assert_true(r.right.duty() == 0.0);
    assert_int_equal(r.ena.duty_ns(), 0);
    DriveStatus s = drive.status();
    assert_int_equal(s.deadman_stops, 1);
    assert_true(s.stopped_by_deadman);
    // It stays stopped, counted once, until the next command.
    for (int i = 0; i < 10; ++i) {
        t += 20 * kNsPerMs;
        drive.update(t);
    }
    assert_int_equal(drive.status().deadman_stops, 1);
    drive.command(DriveCommand{0.1, 0.0}, t);
    t += 20 * kNsPerMs;
    drive.update(t);
    assert_true(r.left.duty() > 0.3);
    assert_false(drive.status().stopped_by_deadman);
    assert_int_equal(drive.stop(), 0);
    assert_true(r.left.duty() == 0.0);
}

static void test_soft_pwm_edges(void**) {
    ManualClock clock(kNsPerSec);
    FakeGpioOutput line(&clock);
    SoftPwm pwm(line);
    assert_int_equal(pwm.enable(true), -EINVAL);  // no period yet
    assert_int_equal(pwm.set_period_ns(1000000), 0);
    assert_int_equal(pwm.set_duty_ns(2000000), -EINVAL);
    assert_int_equal(pwm.set_duty_ns(250000), 0);
    assert_int_equal(pwm.enable(true), 0);
    const TimeNs t0 = clock.now();
    while (clock.now() < t0 + 100 * kNsPerMs) {
        const TimeNs next = pwm.step(clock.now());
        assert_true(next > clock.now());
        clock.sleep_until(next);
    }
    // 100 periods: a rising edge every 1 ms, each high for 250 us exactly.
    const auto& h = line.history();
    assert_int_equal(h.size(), 200);
    TimeNs high_time = 0;
    for (size_t i = 0; i + 1 < h.size(); i += 2) {
        assert_true(h[i].high);
        assert_false(h[i + 1].high);
        assert_int_equal(h[i].t, t0 + static_cast<TimeNs>(i / 2) * kNsPerMs);
        high_time += h[i + 1].t - h[i].t;
    }
    assert_int_equal(high_time, 100 * 250000);
    // A late wake-up (50 us) does not shift the phase of later periods.
    clock.set_wake_latency(50000);
    for (int i = 0; i < 4; ++i)
        clock.sleep_until(pwm.step(clock.now()));
    assert_int_equal((h.back().t - t0) % kNsPerMs, h.back().high ? 50000 : 300000);
    // Duty 0: low and it stays low; full duty: high.
    clock.set_wake_latency(0);
    assert_int_equal(pwm.set_duty_ns(0), 0);
    clock.sleep_until(pwm.step(clock.now()));
    clock.sleep_until(pwm.step(clock.now()));
    assert_false(line.high());
    assert_int_equal(pwm.set_duty_ns(1000000), 0);
    pwm.step(clock.now());
    assert_true(line.high());
    line.fail_with(-EIO);
    assert_int_equal(pwm.set_duty_ns(0), 0);
    pwm.step(clock.now());
    assert_int_equal(pwm.faults(), 1);
}

static void test_soft_pwm_drives_an_l298n(void**) {
    ManualClock clock;
    FakeGpioOutput a, b, en(&clock);
    SoftPwm pwm(en);
    L298nMotor motor(a, b, pwm, false);
    assert_int_equal(motor.init(5000000), 0);  // 200 Hz
    assert_int_equal(motor.set(0.4), 0);
    TimeNs high = 0, last = 0;
    bool was_high = false;
    while (clock.now() < 50 * 5000000) {
        const TimeNs next = pwm.step(clock.now());
        if (was_high) high += clock.now() - last;
        was_high = en.high();
        last = clock.now();
        clock.sleep_until(next);
    }
    assert_int_equal(high, 50 * 2000000);  // 40 % of every period
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_l298n_directions_and_duty),
        cmocka_unit_test(test_l298n_inverted_and_faults),
        cmocka_unit_test(test_drive_motions_and_ramps),
        cmocka_unit_test(test_drive_limits_keep_curvature),
        cmocka_unit_test(test_deadman_stops_without_commands),
        cmocka_unit_test(test_soft_pwm_edges),
        cmocka_unit_test(test_soft_pwm_drives_an_l298n),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
