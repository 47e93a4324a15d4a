// Emulated GPIO output lines and PWM channels: they keep their state and a
// history of changes for tests, and can be told to fail.
#pragma once

#include <cerrno>
#include <cstdint>
#include <vector>

#include "hal/clock.h"
#include "hal/gpio.h"
#include "hal/pwm.h"

namespace suelo::hal {

class FakeGpioOutput final : public GpioOutput {
  public:
    explicit FakeGpioOutput(const Clock* clock = nullptr) : clock_(clock) {}
    int set(bool high) override {
        if (fail_err_) return fail_err_;
        if (history_.empty() || high != high_)
            history_.push_back({clock_ ? clock_->now() : 0, high});
        high_ = high;
        return 0;
    }
    bool high() const { return high_; }
    struct Edge {
        TimeNs t;
        bool high;
    };
    const std::vector<Edge>& history() const { return history_; }
    void fail_with(int err) { fail_err_ = err; }

  private:
    const Clock* clock_;
    bool high_ = false;
    int fail_err_ = 0;
    std::vector<Edge> history_;
};

class FakePwm final : public Pwm {
  public:
    int set_period_ns(uint32_t p) override {
        if (fail_err_) return fail_err_;
        if (p == 0 || duty_ns_ > p) return -EINVAL;  // as the kernel does
        period_ns_ = p;
        return 0;
    }
    int set_duty_ns(uint32_t d) override {
        if (fail_err_) return fail_err_;
        if (d > period_ns_) return -EINVAL;
        duty_ns_ = d;
        return 0;
    }
    int enable(bool on) override {
        if (fail_err_) return fail_err_;
        if (on && period_ns_ == 0) return -EINVAL;
        enabled_ = on;
        return 0;
    }
    uint32_t period_ns() const { return period_ns_; }
    uint32_t duty_ns() const { return duty_ns_; }
    bool enabled() const { return enabled_; }
    double duty_fraction() const { return period_ns_ ? double(duty_ns_) / period_ns_ : 0.0; }
    void fail_with(int err) { fail_err_ = err; }

  private:
    uint32_t period_ns_ = 0;
    uint32_t duty_ns_ = 0;
    bool enabled_ = false;
    int fail_err_ = 0;
};

}  // namespace suelo::hal
