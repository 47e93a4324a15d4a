// The robot's IMU as an ImuSource: the L3GD20H paces the samples (100 Hz);
// each carries the latest accelerometer reading, marked invalid while the
// accelerometer is not delivering. A failing chip degrades the estimate
// (health says which) instead of stopping the firmware; the drivers keep
// retrying it on their own.
#pragma once

#include <atomic>

#include "drivers/imu_chips.h"
#include "hal/imu_source.h"

namespace suelo::drivers {

class ChipImuSource final : public hal::ImuSource {
  public:
    ChipImuSource(L3gd20h& gyro, Lsm303Accel& accel, Lsm303Mag& mag, hal::Clock& clock)
        : gyro_(gyro), accel_(accel), mag_(mag), clock_(clock) {}
    int poll(hal::ImuSample& out) override;
    int poll_mag(hal::MagSample& out) override { return take_mag(out) ? 1 : 0; }
    // The newest magnetometer reading, if one arrived since the last call.
    bool take_mag(hal::MagSample& out);

    // The three chips' health as of the last poll(), for the status message:
    // safe to call from any thread.
    struct Health {
        SensorHealth gyro, accel, mag;
    };
    Health health() const;

  private:
    // A SensorHealth other threads may read (each field relaxed-atomic).
    struct Published {
        std::atomic<SensorState> state{SensorState::kReset};
        std::atomic<uint64_t> samples{0}, bus_errors{0}, resets{0}, config_mismatches{0},
            configure_failures{0}, identity_failures{0}, stuck{0};
        void store(const SensorHealth& h);
        SensorHealth load() const;
    };
    Published pub_gyro_, pub_accel_, pub_mag_;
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
