// Statistics of a window of IMU samples, to tell a robot at rest from one
// that moves: calibration at rest (thesis Eqs. 5.22, 5.31) is refused when
// the window shows motion, and the gyro bias is re-estimated whenever the
// robot stands still (zero-rate update). Fixed-size, no allocation.
#pragma once

#include <cstdint>

#include "base/time.h"

namespace suelo::fusion {

struct RestLimits {
    double max_gyro_std = 0.005;  // rad/s (0.3 deg/s) per axis
    double max_accel_std = 0.1;   // m/s^2 per axis
};

// A window is `samples` samples of the thesis's 100 Hz IMU (Sec. 5.1) in
// time: at least 0.9 and at most 1.2 times that many 10 ms periods long, and
// closed by the n-th sample within those bounds. So a 95-105 Hz IMU gets
// exactly n samples as before, one at 10 kHz gets the same time and not 1 %
// of it, one at 50 Hz the same time and not twice it.
class RestWindow {
  public:
    static constexpr TimeNs kNominalPeriod = 10000000;  // 10 ms

    explicit RestWindow(int samples) : n_(samples) {}
    void add(TimeNs t, const double gyro[3], const double* accel);
    bool full() const {
        const TimeNs span = last_t_ - first_t_, nominal = (n_ - 1) * kNominalPeriod;
        if (count_ < 2 || span < nominal / 10 * 9) return false;
        return count_ >= n_ || span >= nominal / 10 * 12;
    }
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
    TimeNs first_t_ = 0, last_t_ = 0;
    double gs_[3] = {0, 0, 0}, gss_[3] = {0, 0, 0};
    double as_[3] = {0, 0, 0}, ass_[3] = {0, 0, 0};
};

}  // namespace suelo::fusion
