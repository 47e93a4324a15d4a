// PWM in software on a GPIO line, for boards without a free hardware PWM
// channel: one rising and one falling edge per period at absolute times.
// step() is the whole state machine (it sets the line as due at `now` and
// returns when the next edge is due); the firmware runs it in a real-time
// event loop (firmware/robot.cpp), tests run it on a fake clock. The
// setters are atomic, so another thread (the drive loop) may call them.
#pragma once

#include <atomic>
#include <cstdint>

#include "hal/clock.h"
#include "hal/gpio.h"
#include "hal/pwm.h"

namespace suelo::drivers {

class SoftPwm final : public hal::Pwm {
  public:
    explicit SoftPwm(hal::GpioOutput& line) : line_(line) {}

    int set_period_ns(uint32_t period_ns) override;
    int set_duty_ns(uint32_t duty_ns) override;
    int enable(bool on) override;

    // Drives the line as due at `now`; returns the time of the next edge.
    hal::TimeNs step(hal::TimeNs now);
    uint64_t faults() const { return faults_.load(std::memory_order_relaxed); }

  private:
    void drive(bool high);

    hal::GpioOutput& line_;
    std::atomic<uint32_t> period_ns_{0};
    std::atomic<uint32_t> duty_ns_{0};
    std::atomic<bool> enabled_{false};
    // step()'s own state (one thread).
    hal::TimeNs period_start_ = 0;
    bool started_ = false;
    int level_ = -1;  // -1 unknown
    std::atomic<uint64_t> faults_{0};
};

}  // namespace suelo::drivers
