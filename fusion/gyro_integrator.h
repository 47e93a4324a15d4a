// Angles from the gyro: bias of each axis from N samples at rest (thesis
// Eq. 5.22: the mean of the first samples), then trapezoid integration
// (Eqs. 5.38-5.40) at the samples' own timestamps. The integrated yaw is
// good for short-term increments (the heading change between two frames).
// Roll and pitch (relative to the rest attitude) are complementary-filtered
// with the accelerometer's tilt (thesis Eq. 5.44, here with a time
// constant): the gyro passes the chassis wobble, the accelerometer keeps the
// angle from drifting, so tilt changes between frames can be removed from
// the floor shifts the camera sees.
//
// Calibration is refused, and started again, while the samples show motion
// (a rest window whose spread exceeds RestLimits); the refusals are counted
// and logged. After it, whenever a half-second block looks still and its
// mean rate agrees with the bias to within 1 deg/s, the bias is refined
// from it and the heading is held (zero-rate update) until a sample shows
// rotation again.
// The angles at each sample (angles(), last_time()); whoever reads them at
// other instants keeps their history (fusion/angle_history.h: the
// pipeline's frame loop does). Pure computation: no clock, no allocation.
#pragma once

#include <cstdint>

#include "base/time.h"
#include "fusion/angle_history.h"  // BodyAngles
#include "fusion/rest_detector.h"

namespace suelo::fusion {

class GyroIntegrator {
  public:
    GyroIntegrator(int calibration_samples, double tilt_time_constant_s,
                   const RestLimits& limits = RestLimits{})
        : calib_n_(calibration_samples),
          tilt_tau_(tilt_time_constant_s),
          limits_(limits),
          calib_(calibration_samples),
          zupt_(50) {}

    // Samples must arrive in time order; others are ignored and counted.
    // accel (m/s^2) may be null: roll and pitch are then the plain integrals.
    void add(TimeNs t, const double rate[3], const double* accel);
    bool calibrated() const { return calibrated_; }
    const double* bias() const { return bias_; }
    // Accelerometer offset from the rest window (thesis Eq. 5.31): the mean
    // reading minus gravity, taking the floor the robot stood on as level.
    const double* accel_offset() const { return accel_offset_; }
    // The newest sample's time and angles (valid once calibrated).
    TimeNs last_time() const { return last_t_; }
    const BodyAngles& angles() const { return angles_; }
    uint64_t out_of_order() const { return out_of_order_; }
    uint64_t calibration_refusals() const { return refusals_; }
    const char* last_refusal() const { return refusal_; }
    bool still() const { return still_; }
    uint64_t zero_rate_updates() const { return zupts_; }

  private:
    void finish_calibration(const double rate[3]);
    void zero_rate_update(TimeNs t, const double rate[3], const double* accel);

    int calib_n_;
    double tilt_tau_;
    RestLimits limits_;
    RestWindow calib_;
    RestWindow zupt_;
    bool still_ = false;
    uint64_t zupts_ = 0;
    uint64_t refusals_ = 0;
    char refusal_[120] = "";
    double rest_roll_ = 0, rest_pitch_ = 0;
    bool calibrated_ = false;
    double bias_[3] = {0, 0, 0};
    double accel_offset_[3] = {0, 0, 0};
    TimeNs last_t_ = INT64_MIN;
    double last_rate_[3] = {0, 0, 0};
    BodyAngles angles_;
    uint64_t out_of_order_ = 0;
};

}  // namespace suelo::fusion
