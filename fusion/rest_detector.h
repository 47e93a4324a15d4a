// Statistics of a window of IMU samples, to tell a robot at rest from one
// that moves: calibration at rest (thesis Eqs. 5.22, 5.31) is refused when
// the window shows motion, and the gyro bias is re-estimated whenever the
// robot stands still (zero-rate update). Fixed-size, no allocation.
#pragma once

#include <cstdint>

namespace suelo::fusion {

struct RestLimits {
    double max_gyro_std = 0.005;  // rad/s (0.3 deg/s) per axis
    double max_accel_std = 0.1;   // m/s^2 per axis
};

class RestWindow {
  public:
    explicit RestWindow(int samples) : n_(samples) {}
    void add(const double gyro[3], const double* accel);
    bool full() const { return count_ >= n_; }
    // Valid once full: means and standard deviations over the window.
    void gyro_mean(double out[3]) const;
    void accel_mean(double out[3]) const;
    double gyro_std(int axis) const;
    double accel_std(int axis) const;
    bool has_accel() const { return accel_count_ == count_ && count_ > 0; }
    // True when the window looks like a robot at rest. `why` (if given)
    // receives a short reason when not.
    bool at_rest(const RestLimits& lim, char* why, int why_len) const;
    void clear();

  private:
    int n_;
    int count_ = 0;
    int accel_count_ = 0;
    double gs_[3] = {0, 0, 0}, gss_[3] = {0, 0, 0};
    double as_[3] = {0, 0, 0}, ass_[3] = {0, 0, 0};
};

}  // namespace suelo::fusion
