#include "hal/linux/pwm_sysfs.h"

#include <fcntl.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "base/log.h"

namespace suelo::hal {

SysfsPwm::SysfsPwm(Sys& sys, Clock& clock, std::string root, int chip, int channel)
    : sys_(sys),
      clock_(clock),
      chip_dir_(root + "/pwmchip" + std::to_string(chip)),
      channel_dir_(chip_dir_ + "/pwm" + std::to_string(channel)),
      channel_(channel) {}

SysfsPwm::~SysfsPwm() {
    if (opened_ && enabled_) enable(false);
}

int SysfsPwm::open() {
    if (opened_) return 0;
    const std::string enable_path = channel_dir_ + "/enable";
    int fd = sys_.open(enable_path.c_str(), O_WRONLY);
    if (fd == -ENOENT) {
        char text[16];
        std::snprintf(text, sizeof text, "%d", channel_);
        const std::string export_path = chip_dir_ + "/export";
        const int r = sys_write_file(sys_, export_path.c_str(), text);
        if (r < 0 && r != -EBUSY) {
            LOG_ERROR("pwm", "%s: export of channel %d failed: %s", export_path.c_str(), channel_,
                      std::strerror(-r));
            return r;
        }
        // udev applies group permissions to the new attributes shortly after
        // export; poll for them rather than sleeping a fixed time.
        const TimeNs give_up = clock_.now() + 200 * kNsPerMs;
        while ((fd = sys_.open(enable_path.c_str(), O_WRONLY)) < 0 && clock_.now() < give_up)
            clock_.sleep_until(clock_.now() + 5 * kNsPerMs);
    }
    if (fd < 0) {
        LOG_ERROR("pwm", "%s: not writable: %s", enable_path.c_str(), std::strerror(-fd));
        return fd;
    }
    sys_.close(fd);
    opened_ = true;
    return 0;
}

int SysfsPwm::write_attr(const char* attr, uint32_t value) {
    char text[16];
    std::snprintf(text, sizeof text, "%u", value);
    const std::string path = channel_dir_ + "/" + attr;
    const int r = sys_write_file(sys_, path.c_str(), text);
    if (r < 0) {
        ++faults_;
        LOG_WARN_RL("pwm", "%s <- %s failed: %s", path.c_str(), text, std::strerror(-r));
    }
    return r;
}

int SysfsPwm::set_period_ns(uint32_t period_ns) {
    if (!opened_) return -EBADF;
    if (period_ns == 0) return -EINVAL;
    int r;
    if (duty_ns_ > period_ns) {  // shrink duty first so it never exceeds the period
        if ((r = write_attr("duty_cycle", period_ns)) < 0) return r;
        duty_ns_ = period_ns;
    }
    if ((r = write_attr("period", period_ns)) < 0) return r;
    period_ns_ = period_ns;
    return 0;
}

int SysfsPwm::set_duty_ns(uint32_t duty_ns) {
    if (!opened_) return -EBADF;
    if (duty_ns > period_ns_) return -EINVAL;
    const int r = write_attr("duty_cycle", duty_ns);
    if (r == 0) duty_ns_ = duty_ns;
    return r;
}

int SysfsPwm::enable(bool on) {
    if (!opened_) return -EBADF;
    if (on && period_ns_ == 0) return -EINVAL;  // the kernel rejects it too, less clearly
    const int r = write_attr("enable", on ? 1u : 0u);
    if (r == 0) enabled_ = on;
    return r;
}

}  // namespace suelo::hal
