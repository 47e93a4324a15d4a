// /dev/i2c-N through i2c-dev: each transfer is one I2C_RDWR ioctl carrying a
// write message and a read message (repeated start), retried a bounded number
// of times on transient errors.
#pragma once

#include <atomic>
#include <string>

#include "hal/i2c.h"
#include "hal/linux/sys.h"

namespace suelo::hal {

class LinuxI2cBus final : public I2cBus {
  public:
    static constexpr int kMaxAttempts = 3;
    static constexpr int kMaxInterrupts = 16;  // EINTRs retried per transfer
    static constexpr size_t kMaxTransfer = 64;

    LinuxI2cBus(Sys& sys, std::string path);
    ~LinuxI2cBus() override;
    LinuxI2cBus(const LinuxI2cBus&) = delete;
    LinuxI2cBus& operator=(const LinuxI2cBus&) = delete;

    // Opens the device and checks it supports plain I2C combined transfers.
    // Returns 0 or a negative errno (logged once with the path).
    int open();
    int transfer(uint8_t address, const uint8_t* tx, size_t tx_len, uint8_t* rx,
                 size_t rx_len) override;
    I2cStats stats() const override;
    const std::string& path() const { return path_; }

  private:
    Sys& sys_;
    std::string path_;
    int fd_ = -1;
    std::atomic<uint64_t> transfers_{0};
    std::atomic<uint64_t> errors_{0};
    std::atomic<uint64_t> retries_{0};
    std::atomic<uint64_t> interrupted_{0};
};

}  // namespace suelo::hal
