// The L298N dual H-bridge: per motor two direction inputs (IN1/IN2, IN3/IN4)
// on GPIO lines and one enable input (ENA/ENB) driven by PWM for the speed.
//   IN_a IN_b  EN     motor
//    1    0    duty   forward at duty
//    0    1    duty   backward at duty
//    0    0    0      free-running stop (what stop() does)
// The enable goes to 0 before a direction change, so a reversal never drives
// the old direction at the new duty for a moment. Writes that would not
// change anything are skipped (sysfs PWM writes are syscalls). Errors are
// returned and counted; the bridge never aborts.
#pragma once

#include <cstdint>

#include "hal/gpio.h"
#include "hal/pwm.h"

namespace suelo::drivers {

class L298nMotor {
  public:
    // invert: the motor is wired so that "forward" turns it backwards.
    L298nMotor(hal::GpioOutput& in_a, hal::GpioOutput& in_b, hal::Pwm& enable, bool invert);
    // Sets the PWM period (frequency) and drives the motor stopped.
    int init(uint32_t period_ns);
    // duty in [-1, 1] (clamped); the sign is the direction. 0 or -errno.
    int set(double duty);
    int stop() { return set(0.0); }
    double duty() const { return duty_; }
    uint64_t faults() const { return faults_; }

  private:
    int count(int r) {
        if (r < 0) ++faults_;
        return r;
    }
    hal::GpioOutput& in_a_;
    hal::GpioOutput& in_b_;
    hal::Pwm& en_;
    bool invert_;
    uint32_t period_ns_ = 0;
    int direction_ = 2;  // -1, 0, +1; 2 = unknown (write everything)
    uint32_t duty_ns_ = UINT32_MAX;
    double duty_ = 0.0;
    uint64_t faults_ = 0;
};

}  // namespace suelo::drivers
