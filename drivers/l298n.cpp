#include "drivers/l298n.h"

#include <algorithm>
#include <cerrno>
#include <cmath>

namespace suelo::drivers {

L298nMotor::L298nMotor(hal::GpioOutput& in_a, hal::GpioOutput& in_b, hal::Pwm& enable, bool invert)
    : in_a_(in_a), in_b_(in_b), en_(enable), invert_(invert) {}

int L298nMotor::init(uint32_t period_ns) {
    if (period_ns == 0) return -EINVAL;
    int r = count(en_.set_duty_ns(0));
    if (r == 0 || r == -EINVAL) r = count(en_.set_period_ns(period_ns));  // duty 0 fits any period
    if (r == 0) r = count(en_.set_duty_ns(0));
    if (r == 0) r = count(en_.enable(true));
    if (r < 0) return r;
    period_ns_ = period_ns;
    duty_ns_ = 0;
    direction_ = 2;
    return set(0.0);
}

int L298nMotor::set(double duty) {
    if (period_ns_ == 0) return -EBADF;
    if (!std::isfinite(duty)) duty = 0.0;
    duty = std::clamp(duty, -1.0, 1.0);
    const double signed_duty = invert_ ? -duty : duty;
    const uint32_t duty_ns =
        static_cast<uint32_t>(std::lround(std::fabs(signed_duty) * period_ns_));
    const int dir = duty_ns == 0 ? 0 : (signed_duty > 0 ? 1 : -1);
    int first_error = 0;
    auto keep = [&](int r) {
        if (r < 0 && first_error == 0) first_error = r;
    };
    if (dir != direction_) {
        if (duty_ns_ != 0) {
            const int r = count(en_.set_duty_ns(0));
            keep(r);
            if (r == 0) duty_ns_ = 0;
        }
        const int ra = count(in_a_.set(dir > 0));
        const int rb = count(in_b_.set(dir < 0));
        keep(ra);
        keep(rb);
        // Unknown line state after a failed write: rewrite next time.
        direction_ = (ra == 0 && rb == 0) ? dir : 2;
    }
    // Never drive the enable when the direction lines may be wrong.
    const uint32_t want = direction_ == dir ? duty_ns : 0;
    if (want != duty_ns_) {
        const int r = count(en_.set_duty_ns(want));
        keep(r);
        duty_ns_ = r == 0 ? want : UINT32_MAX;
    }
    duty_ = first_error == 0 ? duty : 0.0;
    return first_error;
}

}  // namespace suelo::drivers
