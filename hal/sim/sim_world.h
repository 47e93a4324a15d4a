// The simulated robot's body: differential-drive kinematics driven by what
// the firmware writes to its L298N lines (four direction lines and two
// enables, as the real bridge sees them), with motor lag, mismatched wheels
// and some wheel slip. The camera and the IMU query its state at any time
// of the last second (a 1 ms history), so a frame is rendered at its
// exposure time even when the simulated clock has moved past it.
//
// The sim is the hardware, not the firmware: it takes a mutex so the
// firmware's loop threads (suelo sim --realtime) can share it.
#pragma once

#include <array>
#include <cstdint>
#include <mutex>
#include <random>

#include "hal/clock.h"
#include "hal/gpio.h"
#include "hal/pwm.h"

namespace suelo::sim {

struct WorldParams {
    double wheel_base_m = 0.12;
    double max_wheel_speed_mps = 0.30;  // wheel speed at 100 % duty
    double motor_time_constant_s = 0.06;
    double left_scale = 1.015;  // the two wheels are not quite the same
    double right_scale = 0.990;
    double slip = 0.02;  // relative wheel-speed noise (slowly varying)
    uint32_t seed = 7;
};

struct BodyState {
    hal::TimeNs t = 0;
    double x = 0, y = 0, yaw = 0;  // world (start pose), m and rad
    double v = 0, omega = 0;       // forward speed, yaw rate
    double accel = 0;              // forward acceleration, m/s^2
    double activity = 0;           // |left duty| + |right duty| (motor currents)
};

class SimWorld {
  public:
    SimWorld(const WorldParams& p, hal::TimeNs t0);

    // The state at time t (advances the simulation to t when t is later
    // than what was simulated; earlier times come from the history).
    BodyState at(hal::TimeNs t);
    // L298N inputs at time now: lines 0..3 = IN1..IN4, enables 0 = ENA
    // (left), 1 = ENB (right) as a duty fraction.
    void set_line(int line, bool high, hal::TimeNs now);
    void set_enable(int channel, double duty, hal::TimeNs now);
    double distance();  // metres driven so far

  private:
    static constexpr hal::TimeNs kStep = hal::kNsPerMs;
    static constexpr int kHistory = 1024;
    void advance_locked(hal::TimeNs t);
    double wheel_duty(int side) const;

    WorldParams p_;
    std::mutex mu_;
    BodyState now_;
    double v_left_ = 0, v_right_ = 0;
    double slip_left_ = 0, slip_right_ = 0;
    double distance_ = 0;
    bool line_[4] = {false, false, false, false};
    double enable_[2] = {0, 0};
    std::array<BodyState, kHistory> history_{};
    uint64_t steps_ = 0;
    std::mt19937 rng_;
    std::normal_distribution<double> normal_{0.0, 1.0};
};

// The firmware's view of the bridge inputs: GPIO lines and PWM channels
// that write into the world.
class SimLine final : public hal::GpioOutput {
  public:
    SimLine(SimWorld& w, hal::Clock& c, int line) : w_(w), c_(c), line_(line) {}
    int set(bool high) override {
        w_.set_line(line_, high, c_.now());
        return 0;
    }

  private:
    SimWorld& w_;
    hal::Clock& c_;
    int line_;
};

class SimPwm final : public hal::Pwm {
  public:
    SimPwm(SimWorld& w, hal::Clock& c, int channel) : w_(w), c_(c), ch_(channel) {}
    int set_period_ns(uint32_t p) override;
    int set_duty_ns(uint32_t d) override;
    int enable(bool on) override;

  private:
    void apply() {
        w_.set_enable(ch_, enabled_ && period_ ? double(duty_) / period_ : 0.0, c_.now());
    }
    SimWorld& w_;
    hal::Clock& c_;
    int ch_;
    uint32_t period_ = 0, duty_ = 0;
    bool enabled_ = false;
};

}  // namespace suelo::sim
