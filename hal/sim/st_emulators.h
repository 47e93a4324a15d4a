// Register-file emulators of the IMU chips, for the driver tests and the
// simulator (hal/sim/sim_imu.h), after Zephyr's sensor emulators: power-on
// defaults, read-only identity registers, the reboot bit, data-ready flags that a new sample sets
// and a read of the outputs clears, and a brown-out that forgets the setup.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "hal/emu/i2c_emulator.h"

namespace suelo::sim {

class StChipEmulator : public hal::RegisterFileDevice {
  public:
    // Every write the bus master made, in order.
    std::vector<std::pair<uint8_t, uint8_t>> writes;
    // Freezes the data-ready flag (a hung sensor).
    bool stuck = false;
    void brown_out() { defaults(); }

  protected:
    virtual void defaults() = 0;
    void on_write(uint8_t reg, uint8_t value) override { writes.emplace_back(reg, value); }
};

class L3gd20hEmulator final : public StChipEmulator {
  public:
    L3gd20hEmulator() { defaults(); }
    // Produces a new sample of the given rates (deg/s) at 2000 dps scale.
    void sample(double x_dps, double y_dps, double z_dps);

  private:
    void defaults() override;
    void on_write(uint8_t reg, uint8_t value) override;
    void on_read(uint8_t reg) override;
};

class Lsm303AccelEmulator final : public StChipEmulator {
  public:
    Lsm303AccelEmulator() { defaults(); }
    void sample(double x_g, double y_g, double z_g);

  private:
    void defaults() override;
    void on_write(uint8_t reg, uint8_t value) override;
    void on_read(uint8_t reg) override;
};

class Lsm303MagEmulator final : public StChipEmulator {
  public:
    Lsm303MagEmulator() {
        set_always_increment(true);
        defaults();
    }
    void sample(double x_gauss, double y_gauss, double z_gauss);

  private:
    void defaults() override;
    void on_read(uint8_t reg) override;
};

}  // namespace suelo::sim
