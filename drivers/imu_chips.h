// The three IMU chips of the robot on the StSensor state machine, each
// split into raw I/O (poll) and pure conversion (convert_*), so both are
// tested: conversions against datasheet figures, the drivers against
// register-file emulators on the fake bus.
#pragma once

#include <cstdint>

#include "drivers/l3gd20h_registers.h"
#include "drivers/lsm303_accel_registers.h"
#include "drivers/lsm303_mag_registers.h"
#include "drivers/st_sensor.h"

namespace suelo::drivers {

// Pure conversions of the raw output bytes.
// L3GD20H at 2000 dps: X, Y, Z little endian -> rad/s.
void convert_gyro(const uint8_t raw[6], double out_rad_s[3]);
// LSM303DLHC accel, high resolution +/-2 g: 12-bit left-justified -> m/s^2.
void convert_accel(const uint8_t raw[6], double out_m_s2[3]);
// LSM303DLHC mag, gain 1.3: X, Z, Y big endian -> gauss in X, Y, Z order.
void convert_mag(const uint8_t raw[6], double out_gauss[3]);

class L3gd20h final : public StSensor {
  public:
    L3gd20h(hal::I2cBus& bus, hal::Clock& clock, uint8_t address = l3gd20h::kAddress);
    // 1 with a new sample, 0 otherwise (see StSensor).
    int poll(Vec3Sample& out) { return poll_converted(out, convert_gyro); }
    uint8_t who_am_i() const { return who_am_i_; }

  private:
    int check_identity() override;
    int request_reset() override;
    int read_raw(uint8_t* raw) override;
    uint8_t who_am_i_ = 0;
};

class Lsm303Accel final : public StSensor {
  public:
    Lsm303Accel(hal::I2cBus& bus, hal::Clock& clock, uint8_t address = lsm303_accel::kAddress);
    int poll(Vec3Sample& out) { return poll_converted(out, convert_accel); }

  private:
    int check_identity() override;
    int request_reset() override;
    int read_raw(uint8_t* raw) override;
};

class Lsm303Mag final : public StSensor {
  public:
    Lsm303Mag(hal::I2cBus& bus, hal::Clock& clock, uint8_t address = lsm303_mag::kAddress);
    int poll(Vec3Sample& out) { return poll_converted(out, convert_mag); }

  private:
    int check_identity() override;
    int request_reset() override;
    int read_raw(uint8_t* raw) override;
};

}  // namespace suelo::drivers
