// An I2C bus hosting emulated chips, for the simulator and the driver tests
// (after Zephyr's emulators and ArduPilot's SITL I2C): each chip is a
// 256-byte register file with the ST sub-address protocol (first written byte
// is the register, bit 7 auto-increments), per-register hooks, and fault
// injection.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <map>

#include "hal/i2c.h"

namespace suelo::hal {

class RegisterFileDevice {
  public:
    // Bit 7 of the sub-address: step the register pointer across a burst.
    static constexpr uint8_t kAutoIncrement = 0x80;

    RegisterFileDevice() { regs_.fill(0); }
    virtual ~RegisterFileDevice() = default;

    uint8_t reg(uint8_t r) const { return regs_[r]; }
    void set_reg(uint8_t r, uint8_t v) { regs_[r] = v; }
    // Registers the bus master may not change (WHO_AM_I, outputs).
    void set_read_only(uint8_t r, bool ro = true) { read_only_[r] = ro; }
    // Registers that fail (NACK) when touched, to test error propagation.
    void fail_register(uint8_t r, int err) { fail_[r] = err; }
    void clear_failures() { fail_.fill(0); }

    // Chip behaviour hooks, e.g. latching new samples when output registers
    // are read, or a soft reset bit.
    virtual void on_read(uint8_t /*reg*/) {}
    virtual void on_write(uint8_t /*reg*/, uint8_t /*value*/) {}

    // Chips that step the register pointer without the sub-address bit 7
    // (the LSM303DLHC magnetometer does).
    void set_always_increment(bool on) { always_increment_ = on; }

    // The protocol: called by I2cEmulator.
    int handle(const uint8_t* tx, size_t tx_len, uint8_t* rx, size_t rx_len);
    uint64_t writes() const { return writes_; }

  private:
    std::array<uint8_t, 256> regs_{};
    std::array<bool, 256> read_only_{};
    std::array<int, 256> fail_{};
    void advance() { pointer_ = static_cast<uint8_t>((pointer_ + 1) & 0x7f); }

    uint8_t pointer_ = 0;
    bool increment_ = false;
    bool always_increment_ = false;
    uint64_t writes_ = 0;
};

class I2cEmulator final : public I2cBus {
  public:
    void attach(uint8_t address, RegisterFileDevice& dev) { devices_[address] = &dev; }
    void detach(uint8_t address) { devices_.erase(address); }
    // The next n transfers fail with err before reaching any device.
    void fail_next(int n, int err) {
        fail_count_ = n;
        fail_err_ = err;
    }
    int transfer(uint8_t address, const uint8_t* tx, size_t tx_len, uint8_t* rx,
                 size_t rx_len) override;
    I2cStats stats() const override { return stats_; }

  private:
    std::map<uint8_t, RegisterFileDevice*> devices_;
    int fail_count_ = 0;
    int fail_err_ = 0;
    I2cStats stats_;
};

}  // namespace suelo::hal
