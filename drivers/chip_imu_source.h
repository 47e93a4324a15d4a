// The robot's IMU as an ImuSource: the L3GD20H paces the samples (100 Hz);
// each carries the latest accelerometer reading, marked invalid while the
// accelerometer is not delivering. A failing chip degrades the estimate
// (health says which) instead of stopping the firmware; the drivers keep
// retrying it on their own.
#pragma once

#include "drivers/imu_chips.h"
#include "hal/imu_sample.h"

namespace suelo::drivers {

class ChipImuSource final : public hal::ImuSource {
  public:
    ChipImuSource(L3gd20h& gyro, Lsm303Accel& accel, Lsm303Mag& mag, hal::Clock& clock)
        : gyro_(gyro), accel_(accel), mag_(mag), clock_(clock) {}
    int poll(hal::ImuSample& out) override;
    int poll_mag(hal::MagSample& out) override { return take_mag(out) ? 1 : 0; }
    // The newest magnetometer reading, if one arrived since the last call.
    bool take_mag(hal::MagSample& out);

  private:
    static constexpr hal::TimeNs kAccelStale = 50 * hal::kNsPerMs;
    L3gd20h& gyro_;
    Lsm303Accel& accel_;
    Lsm303Mag& mag_;
    hal::Clock& clock_;
    Vec3Sample last_accel_{};
    bool have_accel_ = false;
    hal::MagSample mag_sample_{};
    bool mag_new_ = false;
};

}  // namespace suelo::drivers
