// Heading from the gyro's z axis: bias from N samples at rest (thesis
// Eq. 5.22: the mean of the first samples), then trapezoid integration
// (Eqs. 5.38-5.40) at the samples' own timestamps. Keeps a short history so
// the yaw can be read at any recent instant (a frame's exposure time).
// Pure computation: fed samples, no clock, no allocation.
#pragma once

#include <array>
#include <cstdint>

#include "hal/clock.h"

namespace suelo::fusion {

class GyroYaw {
  public:
    explicit GyroYaw(int calibration_samples) : calib_n_(calibration_samples) {}

    // Samples must arrive in time order; others are ignored and counted.
    void add(hal::TimeNs t, double rate_z);
    bool calibrated() const { return calibrated_; }
    double bias() const { return bias_; }
    hal::TimeNs last_time() const { return count_ ? hist_[(head_ + kHist - 1) % kHist].t : 0; }
    // Integrated yaw (rad, from the end of calibration) at time t: linear
    // between stored samples, held at the ends of the history. False before
    // calibration or with no sample yet.
    bool yaw_at(hal::TimeNs t, double& yaw) const;
    uint64_t out_of_order() const { return out_of_order_; }

  private:
    static constexpr int kHist = 256;
    struct Entry {
        hal::TimeNs t;
        double yaw;
    };
    int calib_n_;
    int calib_seen_ = 0;
    double calib_sum_ = 0.0;
    bool calibrated_ = false;
    double bias_ = 0.0;
    hal::TimeNs last_t_ = INT64_MIN;
    double last_rate_ = 0.0;
    double yaw_ = 0.0;
    std::array<Entry, kHist> hist_{};
    int head_ = 0;
    int count_ = 0;
    uint64_t out_of_order_ = 0;
};

}  // namespace suelo::fusion
