// The common life of the ST IMU chips on I2C (after PX4's ST drivers): an
// explicit state machine
//   RESET -> WAIT_FOR_RESET -> CONFIGURE -> READ   (-> FAILED, retried later)
// driven by poll() from the IMU loop, never blocking: waits are deadlines on
// the HAL clock. The configuration is a table of {register, set, clear}
// bits, written and read back at CONFIGURE, and re-checked one entry per
// sample while reading, so a chip reset by a brown-out is noticed and
// configured again. Faults are counted, not fatal; a run of them resets the
// chip, and a chip that cannot be configured is retried with back-off.
#pragma once

#include <cstddef>
#include <cstdint>

#include "hal/clock.h"
#include "hal/i2c.h"

namespace suelo::drivers {

struct Vec3Sample {
    hal::TimeNs t = 0;
    double v[3] = {0, 0, 0};
};

struct RegisterSetting {
    uint8_t reg;
    uint8_t set_bits;
    uint8_t clear_bits;
};

enum class SensorState : uint8_t { kReset, kWaitForReset, kConfigure, kRead, kFailed };
const char* sensor_state_name(SensorState s);

struct SensorHealth {
    SensorState state = SensorState::kReset;
    uint64_t samples = 0;
    uint64_t bus_errors = 0;
    uint64_t resets = 0;
    uint64_t config_mismatches = 0;  // found while reading: the chip lost its setup
    uint64_t configure_failures = 0;
    uint64_t identity_failures = 0;
    uint64_t stuck = 0;  // no new data for too long
    bool healthy() const { return state == SensorState::kRead; }
};

class StSensor {
  public:
    virtual ~StSensor() = default;
    const SensorHealth& health() const { return health_; }
    SensorState state() const { return health_.state; }
    uint8_t address() const { return address_; }

  protected:
    static constexpr hal::TimeNs kResetWait = 20 * hal::kNsPerMs;
    static constexpr hal::TimeNs kRetryAfterFailure = hal::kNsPerSec;
    static constexpr int kMaxConsecutiveErrors = 5;
    static constexpr int kMaxConfigureAttempts = 3;

    StSensor(hal::I2cBus& bus, hal::Clock& clock, uint8_t address, const RegisterSetting* table,
             size_t table_len, hal::TimeNs sample_period, bool auto_increment_bit);

    // Chip specifics.
    virtual int check_identity() = 0;  // 0 or -ENODEV
    virtual int request_reset() = 0;   // start a reboot of the register contents
    // Reads the data-ready flag and, when set, the raw output bytes. Returns
    // 1 with raw filled, 0 when no new data, or a negative errno.
    virtual int read_raw(uint8_t* raw) = 0;

    // One step of the state machine. Returns 1 when `raw` holds a new sample
    // (timestamped in `t`), 0 otherwise.
    int step(uint8_t* raw, hal::TimeNs& t);

    int read_regs(uint8_t reg, uint8_t* out, size_t n);
    int write_reg(uint8_t reg, uint8_t value);
    // The gyro's and accelerometer's read: a status register followed by the
    // six output bytes, in one burst. 1 with raw filled when `ready` is set.
    int read_status_burst(uint8_t status_reg, uint8_t ready, uint8_t* raw);
    // One step, converted: 1 with `out` filled.
    int poll_converted(Vec3Sample& out, void (*convert)(const uint8_t raw[6], double v[3]));

    hal::I2cBus& bus_;
    hal::Clock& clock_;

  private:
    int configure();
    void step_reset(hal::TimeNs now);
    void step_configure(hal::TimeNs now);
    bool configuration_holds();
    int step_read(uint8_t* raw, hal::TimeNs& t, hal::TimeNs now);
    void fault(int err);

    const uint8_t address_;
    const RegisterSetting* table_;
    const size_t table_len_;
    const hal::TimeNs period_;
    const bool auto_increment_bit_;
    // ST chips step the register pointer across a burst when bit 7 of the
    // sub-address is set.
    static constexpr uint8_t kAutoIncrement = 0x80;
    SensorHealth health_;
    hal::TimeNs deadline_ = 0;
    hal::TimeNs last_data_ = 0;
    int consecutive_errors_ = 0;
    int configure_attempts_ = 0;
    size_t check_index_ = 0;
};

}  // namespace suelo::drivers
