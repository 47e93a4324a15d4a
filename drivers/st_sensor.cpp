#include "drivers/st_sensor.h"

#include <cerrno>
#include <cstring>

#include "base/log.h"

namespace suelo::drivers {

const char* sensor_state_name(SensorState s) {
    switch (s) {
        case SensorState::kReset:
            return "reset";
        case SensorState::kWaitForReset:
            return "wait-for-reset";
        case SensorState::kConfigure:
            return "configure";
        case SensorState::kRead:
            return "read";
        case SensorState::kFailed:
            return "failed";
    }
    return "?";
}

StSensor::StSensor(hal::I2cBus& bus, hal::Clock& clock, uint8_t address,
                   const RegisterSetting* table, size_t table_len, hal::TimeNs sample_period,
                   bool auto_increment_bit)
    : bus_(bus),
      clock_(clock),
      address_(address),
      table_(table),
      table_len_(table_len),
      period_(sample_period),
      auto_increment_bit_(auto_increment_bit) {}

int StSensor::read_regs(uint8_t reg, uint8_t* out, size_t n) {
    const uint8_t sub = (n > 1 && auto_increment_bit_) ? (reg | kAutoIncrement) : reg;
    return hal::i2c_read_registers(bus_, address_, sub, out, n);
}

int StSensor::write_reg(uint8_t reg, uint8_t value) {
    return hal::i2c_write_register(bus_, address_, reg, value);
}

int StSensor::read_status_burst(uint8_t status_reg, uint8_t ready, uint8_t* raw) {
    uint8_t buf[7];
    const int res = read_regs(status_reg, buf, sizeof buf);
    if (res < 0) return res;
    if ((buf[0] & ready) == 0) return 0;
    for (int i = 0; i < 6; ++i)
        raw[i] = buf[i + 1];
    return 1;
}

int StSensor::poll_converted(Vec3Sample& out, void (*convert)(const uint8_t raw[6], double v[3])) {
    uint8_t raw[6];
    hal::TimeNs t = 0;
    if (step(raw, t) != 1) return 0;
    out.t = t;
    convert(raw, out.v);
    return 1;
}

void StSensor::fault(int err) {
    ++health_.bus_errors;
    if (++consecutive_errors_ >= kMaxConsecutiveErrors) {
        LOG_WARN_RL("imu", "0x%02x: %d bus errors in a row (%s): resetting the chip", address_,
                    consecutive_errors_, std::strerror(-err));
        consecutive_errors_ = 0;
        health_.state = SensorState::kReset;
    }
}

int StSensor::configure() {
    for (size_t i = 0; i < table_len_; ++i) {
        uint8_t v = 0;
        int r = read_regs(table_[i].reg, &v, 1);
        if (r < 0) return r;
        const uint8_t want = static_cast<uint8_t>((v & ~table_[i].clear_bits) | table_[i].set_bits);
        if ((r = write_reg(table_[i].reg, want)) < 0) return r;
        uint8_t back = 0;
        if ((r = read_regs(table_[i].reg, &back, 1)) < 0) return r;
        if (back != want) {
            LOG_WARN_RL("imu", "0x%02x: register 0x%02x reads 0x%02x after writing 0x%02x",
                        address_, table_[i].reg, back, want);
            return -EIO;
        }
    }
    return 0;
}

int StSensor::step(uint8_t* raw, hal::TimeNs& t) {
    const hal::TimeNs now = clock_.now();
    switch (health_.state) {
        case SensorState::kFailed:
            if (now < deadline_) return 0;
            configure_attempts_ = 0;
            health_.state = SensorState::kReset;
            [[fallthrough]];
        case SensorState::kReset:
            step_reset(now);
            return 0;
        case SensorState::kWaitForReset:
            if (now < deadline_) return 0;
            health_.state = SensorState::kConfigure;
            [[fallthrough]];
        case SensorState::kConfigure:
            step_configure(now);
            return 0;
        case SensorState::kRead:
            return step_read(raw, t, now);
    }
    return 0;
}

// RESET: is it the chip we drive? Then reboot it and wait.
void StSensor::step_reset(hal::TimeNs now) {
    ++health_.resets;
    const int id = check_identity();
    if (id < 0) {
        if (id == -ENODEV)
            ++health_.identity_failures;
        else
            ++health_.bus_errors;
        health_.state = SensorState::kFailed;
        deadline_ = now + kRetryAfterFailure;
        return;
    }
    if (request_reset() < 0) {
        ++health_.bus_errors;
        health_.state = SensorState::kFailed;
        deadline_ = now + kRetryAfterFailure;
        return;
    }
    health_.state = SensorState::kWaitForReset;
    deadline_ = now + kResetWait;
}

// CONFIGURE: the table, verified; a few attempts, then the back-off.
void StSensor::step_configure(hal::TimeNs now) {
    const int r = configure();
    if (r < 0) {
        ++health_.configure_failures;
        if (++configure_attempts_ >= kMaxConfigureAttempts) {
            LOG_ERROR_RL("imu", "0x%02x: cannot configure (%s); retrying in 1 s", address_,
                         std::strerror(-r));
            health_.state = SensorState::kFailed;
            deadline_ = now + kRetryAfterFailure;
        } else {
            health_.state = SensorState::kReset;
        }
        return;
    }
    configure_attempts_ = 0;
    consecutive_errors_ = 0;
    last_data_ = now;
    health_.state = SensorState::kRead;
}

// One configuration register per cycle, read back: false (and CONFIGURE
// next) when the chip has lost it (a brown-out reset it), or on a fault.
bool StSensor::configuration_holds() {
    if (table_len_ == 0) return true;
    const RegisterSetting& s = table_[check_index_];
    check_index_ = (check_index_ + 1) % table_len_;
    uint8_t v = 0;
    const int c = read_regs(s.reg, &v, 1);
    if (c < 0) {
        fault(c);
        return false;
    }
    if ((v & s.set_bits) != s.set_bits || (v & s.clear_bits) != 0) {
        ++health_.config_mismatches;
        LOG_WARN_RL("imu", "0x%02x: register 0x%02x is 0x%02x: chip was reset, configuring again",
                    address_, s.reg, v);
        health_.state = SensorState::kConfigure;
        return false;
    }
    return true;
}

// READ: a sample when there is a new one; no new data for ten periods
// resets the chip.
int StSensor::step_read(uint8_t* raw, hal::TimeNs& t, hal::TimeNs now) {
    const int r = read_raw(raw);
    if (r < 0) {
        fault(r);
        return 0;
    }
    if (!configuration_holds()) return 0;
    if (r == 0) {
        if (now - last_data_ > 10 * period_) {
            ++health_.stuck;
            LOG_WARN_RL("imu", "0x%02x: no new data for %lld ms: resetting", address_,
                        static_cast<long long>((now - last_data_) / hal::kNsPerMs));
            health_.state = SensorState::kReset;
        }
        return 0;
    }
    consecutive_errors_ = 0;
    last_data_ = now;
    t = now;  // timestamped where it is taken
    ++health_.samples;
    return 1;
}

}  // namespace suelo::drivers
