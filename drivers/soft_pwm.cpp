#include "drivers/soft_pwm.h"

#include <cerrno>

namespace suelo::drivers {

int SoftPwm::set_period_ns(uint32_t period_ns) {
    // The kernel's rules, so the L298N driver can use either backend.
    if (period_ns == 0 || duty_ns_.load() > period_ns) return -EINVAL;
    period_ns_.store(period_ns);
    return 0;
}

int SoftPwm::set_duty_ns(uint32_t duty_ns) {
    if (duty_ns > period_ns_.load()) return -EINVAL;
    duty_ns_.store(duty_ns);
    return 0;
}

int SoftPwm::enable(bool on) {
    if (on && period_ns_.load() == 0) return -EINVAL;
    enabled_.store(on);
    return 0;
}

void SoftPwm::drive(bool high) {
    if (level_ == static_cast<int>(high)) return;
    if (line_.set(high) < 0) {
        faults_.fetch_add(1, std::memory_order_relaxed);
        level_ = -1;  // unknown: write again next edge
        return;
    }
    level_ = high;
}

hal::TimeNs SoftPwm::step(hal::TimeNs now) {
    const hal::TimeNs period = period_ns_.load(std::memory_order_relaxed);
    const hal::TimeNs duty = duty_ns_.load(std::memory_order_relaxed);
    if (!enabled_.load(std::memory_order_relaxed) || period == 0 || duty == 0) {
        drive(false);
        started_ = false;
        return now + (period ? period : 10 * hal::kNsPerMs);
    }
    if (!started_ || now >= period_start_ + period) {
        // A new period: on schedule, or restarted after a long stall.
        period_start_ = started_ && now < period_start_ + 2 * period ? period_start_ + period : now;
        started_ = true;
    }
    if (duty >= period) {
        drive(true);
        return period_start_ + period;
    }
    if (now < period_start_ + duty) {
        drive(true);
        return period_start_ + duty;
    }
    drive(false);
    return period_start_ + period;
}

}  // namespace suelo::drivers
