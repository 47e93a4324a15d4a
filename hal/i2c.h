// I2C bus: one combined write-then-read transfer to a 7-bit address, as one
// bus transaction with a repeated start (Linux I2C_RDWR). Register helpers sit
// on top of it.
#pragma once

#include <cstddef>
#include <cstdint>

namespace suelo::hal {

struct I2cStats {
    uint64_t transfers = 0;
    uint64_t errors = 0;       // transfers that failed after all retries
    uint64_t retries = 0;      // extra attempts made
    uint64_t interrupted = 0;  // calls interrupted by a signal (EINTR), retried at once
};

class I2cBus {
  public:
    virtual ~I2cBus() = default;
    // Writes tx_len bytes, then (repeated start) reads rx_len bytes. Either
    // length may be zero, not both. Returns 0 or a negative errno
    // (-ENXIO/-EREMOTEIO for a NACK, -ETIMEDOUT, -EIO, ...).
    virtual int transfer(uint8_t address, const uint8_t* tx, size_t tx_len, uint8_t* rx,
                         size_t rx_len) = 0;
    virtual I2cStats stats() const = 0;
};

int i2c_read_registers(I2cBus& bus, uint8_t address, uint8_t reg, uint8_t* out, size_t n);
int i2c_write_register(I2cBus& bus, uint8_t address, uint8_t reg, uint8_t value);

}  // namespace suelo::hal
