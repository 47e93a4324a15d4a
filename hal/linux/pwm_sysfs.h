// Linux PWM through sysfs: /sys/class/pwm/pwmchipN/{export,pwmM/{period,
// duty_cycle,enable}}. The kernel refuses a duty cycle above the period, so
// writes are ordered to keep duty <= period at every step.
#pragma once

#include <string>

#include "hal/clock.h"
#include "hal/linux/sys.h"
#include "hal/pwm.h"

namespace suelo::hal {

class SysfsPwm final : public Pwm {
  public:
    // root is normally "/sys/class/pwm".
    SysfsPwm(Sys& sys, Clock& clock, std::string root, int chip, int channel);
    ~SysfsPwm() override;
    SysfsPwm(const SysfsPwm&) = delete;
    SysfsPwm& operator=(const SysfsPwm&) = delete;

    // Exports the channel if needed and waits (bounded, 200 ms) for udev to
    // make its attributes writable. 0 or a negative errno.
    int open();
    int set_period_ns(uint32_t period_ns) override;
    int set_duty_ns(uint32_t duty_ns) override;
    int enable(bool on) override;
    uint64_t faults() const { return faults_; }

  private:
    int write_attr(const char* attr, uint32_t value);

    Sys& sys_;
    Clock& clock_;
    std::string chip_dir_;
    std::string channel_dir_;
    int channel_;
    bool opened_ = false;
    bool enabled_ = false;
    uint32_t period_ns_ = 0;
    uint32_t duty_ns_ = 0;
    uint64_t faults_ = 0;
};

}  // namespace suelo::hal
