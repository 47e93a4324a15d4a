// One PWM channel (L298N ENA/ENB speed input).
#pragma once

#include <cstdint>

namespace suelo::hal {

class Pwm {
  public:
    virtual ~Pwm() = default;
    // All return 0 or a negative errno. Duty must not exceed the period.
    virtual int set_period_ns(uint32_t period_ns) = 0;
    virtual int set_duty_ns(uint32_t duty_ns) = 0;
    virtual int enable(bool on) = 0;
};

}  // namespace suelo::hal
