#include "hal/linux/i2c_linux.h"

#include <fcntl.h>
#include <linux/i2c-dev.h>
#include <linux/i2c.h>

#include <cerrno>
#include <cstring>

#include "base/log.h"

namespace suelo::hal {
namespace {

// A NACK (no device, wrong address) will not go away by retrying at once;
// arbitration loss, timeouts and glitches may.
bool transient(int err) {
    return err == -EAGAIN || err == -ETIMEDOUT || err == -EIO;
}

}  // namespace

LinuxI2cBus::LinuxI2cBus(Sys& sys, std::string path) : sys_(sys), path_(std::move(path)) {}

LinuxI2cBus::~LinuxI2cBus() {
    if (fd_ >= 0) sys_.close(fd_);
}

int LinuxI2cBus::open() {
    if (fd_ >= 0) return 0;
    const int fd = sys_.open(path_.c_str(), O_RDWR);
    if (fd < 0) return fd;  // the caller reports it, with its key
    unsigned long funcs = 0;
    int r = sys_.ioctl(fd, I2C_FUNCS, &funcs);
    if (r < 0) {
        LOG_ERROR("i2c", "%s: I2C_FUNCS failed: %s", path_.c_str(), std::strerror(-r));
        sys_.close(fd);
        return r;
    }
    if ((funcs & I2C_FUNC_I2C) == 0) {
        LOG_ERROR("i2c", "%s: adapter cannot do combined I2C transfers (funcs 0x%lx)",
                  path_.c_str(), funcs);
        sys_.close(fd);
        return -EOPNOTSUPP;
    }
    fd_ = fd;
    return 0;
}

int LinuxI2cBus::transfer(uint8_t address, const uint8_t* tx, size_t tx_len, uint8_t* rx,
                          size_t rx_len) {
    if (fd_ < 0) return -EBADF;
    if ((tx_len == 0 && rx_len == 0) || tx_len > kMaxTransfer || rx_len > kMaxTransfer ||
        address > 0x7f)
        return -EINVAL;
    i2c_msg msgs[2];
    uint32_t n = 0;
    if (tx_len > 0) {
        msgs[n++] = i2c_msg{address, 0, static_cast<uint16_t>(tx_len), const_cast<uint8_t*>(tx)};
    }
    if (rx_len > 0) {
        msgs[n++] = i2c_msg{address, I2C_M_RD, static_cast<uint16_t>(rx_len), rx};
    }
    i2c_rdwr_ioctl_data data{msgs, n};
    transfers_.fetch_add(1, std::memory_order_relaxed);
    int r = 0;
    int interrupted = 0;
    for (int attempt = 0; attempt < kMaxAttempts; ++attempt) {
        if (attempt > 0) retries_.fetch_add(1, std::memory_order_relaxed);
        r = sys_.ioctl(fd_, I2C_RDWR, &data);
        // A signal before the transfer started: not the bus's fault, so it
        // does not use up an attempt (but a signal storm cannot hang the loop).
        while (r == -EINTR && interrupted < kMaxInterrupts) {
            ++interrupted;
            interrupted_.fetch_add(1, std::memory_order_relaxed);
            r = sys_.ioctl(fd_, I2C_RDWR, &data);
        }
        // I2C_RDWR returns the number of messages transferred.
        if (r == static_cast<int>(n)) return 0;
        if (r >= 0) r = -EIO;  // partial transfer
        if (!transient(r)) break;
    }
    errors_.fetch_add(1, std::memory_order_relaxed);
    LOG_WARN_RL("i2c", "%s: transfer to 0x%02x failed: %s", path_.c_str(), address,
                std::strerror(-r));
    return r;
}

I2cStats LinuxI2cBus::stats() const {
    return I2cStats{transfers_.load(), errors_.load(), retries_.load(), interrupted_.load()};
}

}  // namespace suelo::hal
