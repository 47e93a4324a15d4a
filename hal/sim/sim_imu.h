// The simulated IMU, at the register level: an I2C bus carrying the three
// chip emulators (hal/sim/st_emulators.h), so the firmware's own L3GD20H and
// LSM303DLHC drivers run against it unmodified. Before each transfer the
// emulators are given the samples due by then (gyro 95 Hz, accelerometer
// 100 Hz, magnetometer 30 Hz: the rates the drivers configure), computed
// from the body's motion at each sample's time: rates and specific force
// with bias and noise (the chips quantize them themselves), and the earth's
// field with a hard-iron offset and a disturbance that grows with the motor
// currents.
#pragma once

#include <random>

#include "hal/clock.h"
#include "hal/emu/i2c_emulator.h"
#include "hal/sim/sim_world.h"
#include "hal/sim/st_emulators.h"

namespace suelo::sim {

struct ImuParams {
    double gyro_bias_dps[3] = {0.35, -0.25, 0.55};
    double gyro_noise_dps = 0.06;   // RMS per sample
    double gyro_scale_error = 0.0;  // reads (1 + this) times the true rate
    hal::TimeNs delay_ns = 0;       // each sample stamped this much after what it measured
    double accel_bias_g[3] = {0.012, -0.018, 0.010};
    double accel_noise_g = 0.003;
    double mag_horizontal_gauss = 0.22;
    double mag_down_gauss = 0.40;
    double mag_north_deg = 30.0;  // direction of north from the start heading
    double mag_hard_iron[3] = {0.04, -0.03, 0.02};
    double mag_noise_gauss = 0.002;
    double motor_disturbance_gauss = 0.03;  // per unit of motor duty, fixed body direction
    uint8_t gyro_address = 0x6b, accel_address = 0x19, mag_address = 0x1e;
    uint32_t seed = 5;
};

class SimImuBus final : public hal::I2cBus {
  public:
    SimImuBus(const ImuParams& p, SimWorld& world, hal::Clock& clock);
    int transfer(uint8_t address, const uint8_t* tx, size_t tx_len, uint8_t* rx,
                 size_t rx_len) override;
    hal::I2cStats stats() const override { return bus_.stats(); }

  private:
    void feed(hal::TimeNs now);
    double n(double sigma) { return sigma * normal_(rng_); }

    ImuParams p_;
    SimWorld& world_;
    hal::Clock& clock_;
    hal::I2cEmulator bus_;
    L3gd20hEmulator gyro_;
    Lsm303AccelEmulator accel_;
    Lsm303MagEmulator mag_;
    hal::TimeNs next_gyro_ = 0, next_accel_ = 0, next_mag_ = 0;
    bool started_ = false;
    std::mt19937 rng_;
    std::normal_distribution<double> normal_{0.0, 1.0};
};

}  // namespace suelo::sim
