// GPIO output lines through libgpiod 1.6 (the character device
// /dev/gpiochipN). libgpiod issues its own ioctls, so this backend is not
// behind Sys: its tests cover the error paths a machine without GPIO
// chips can reach; line logic is tested through hal/fake.
#pragma once

#include <string>

#include "hal/gpio.h"

struct gpiod_chip;
struct gpiod_line;

namespace suelo::hal {

class GpiodOutput final : public GpioOutput {
  public:
    GpiodOutput() = default;
    ~GpiodOutput() override;
    GpiodOutput(const GpiodOutput&) = delete;
    GpiodOutput& operator=(const GpiodOutput&) = delete;

    // chip is a name ("gpiochip0") or a path ("/dev/gpiochip0"). Requests the
    // line as an output driven to `initial`. 0 or a negative errno.
    int open(const std::string& chip, unsigned offset, bool initial, const char* consumer);
    int set(bool high) override;
    uint64_t faults() const { return faults_; }

  private:
    gpiod_chip* chip_ = nullptr;
    gpiod_line* line_ = nullptr;
    std::string name_;
    uint64_t faults_ = 0;
};

}  // namespace suelo::hal
