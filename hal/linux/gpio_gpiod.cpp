#include "hal/linux/gpio_gpiod.h"

#include <gpiod.h>

#include <cerrno>
#include <cstring>

#include "base/log.h"

namespace suelo::hal {

GpiodOutput::~GpiodOutput() {
    if (line_) gpiod_line_release(line_);
    if (chip_) gpiod_chip_close(chip_);
}

int GpiodOutput::open(const std::string& chip, unsigned offset, bool initial,
                      const char* consumer) {
    if (chip_) return -EBUSY;
    name_ = chip + ":" + std::to_string(offset);
    chip_ = gpiod_chip_open_lookup(chip.c_str());
    if (!chip_) {
        return errno ? -errno : -ENODEV;  // the caller reports it, with its key
    }
    line_ = gpiod_chip_get_line(chip_, offset);
    if (!line_) {
        const int err = errno ? -errno : -EINVAL;
        LOG_ERROR("gpio", "%s: no such line: %s", name_.c_str(), std::strerror(-err));
        gpiod_chip_close(chip_);
        chip_ = nullptr;
        return err;
    }
    if (gpiod_line_request_output(line_, consumer, initial ? 1 : 0) < 0) {
        const int err = errno ? -errno : -EIO;
        LOG_ERROR("gpio", "%s: request as output failed: %s", name_.c_str(), std::strerror(-err));
        line_ = nullptr;
        gpiod_chip_close(chip_);
        chip_ = nullptr;
        return err;
    }
    return 0;
}

int GpiodOutput::set(bool high) {
    if (!line_) return -EBADF;
    if (gpiod_line_set_value(line_, high ? 1 : 0) < 0) {
        ++faults_;
        const int err = errno ? -errno : -EIO;
        LOG_WARN_RL("gpio", "%s: set failed: %s", name_.c_str(), std::strerror(-err));
        return err;
    }
    return 0;
}

}  // namespace suelo::hal
