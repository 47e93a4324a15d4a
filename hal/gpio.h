// A GPIO output line (H-bridge direction inputs, software-PWM enables).
#pragma once

namespace suelo::hal {

class GpioOutput {
  public:
    virtual ~GpioOutput() = default;
    // Drives the line high (true) or low. Returns 0 or a negative errno.
    virtual int set(bool high) = 0;
};

}  // namespace suelo::hal
