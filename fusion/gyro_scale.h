// The gyro's yaw scale error, learned from vision while it is trusted. A
// MEMS gyro's sensitivity is off by up to a few percent (the L3GD20H's
// datasheet: +-2 % over temperature), which no bias estimate absorbs: the
// error grows with the rotation, 1.8 deg per 90 deg turn at 2 %. Per frame
// with a trusted vision rotation v and the gyro's g over dt, the
// discrepancy rate (g - v) / dt is, to first order,
//     (g - v) / dt = s' (g / dt) + b'
// with s' = s / (1 + s) for a gyro reading (1 + s) times the true rate, and
// b' a bias. An exponentially weighted least-squares fit of that line over
// tau seconds gives s'; the gyro's increment is corrected to g (1 - s').
// The fit takes chunks of `chunk_s`, not frames: a frame's gyro increment
// holds zero, one or two of the gyro's samples (95 Hz against the camera's
// 90), and a regressor that noisy pulls the slope towards one.
// The fit's slope is pulled towards zero by a prior worth `prior_rate_rps`
// of turning (no turns: no scale), shrunk by two standard errors (noise
// alone corrects nothing) and clamped to +-max_scale. Pure
// computation, no allocation.
#pragma once

namespace suelo::fusion {

struct GyroScaleParams {
    double time_constant_s = 60.0;  // tau: the fit's memory
    double prior_rate_rps = 0.1;    // the prior's weight, as a spread of turn rates (6 deg/s)
    double max_scale = 0.05;        // |s'| at most
    double chunk_s = 0.25;          // increments summed this long make one point of the fit
};

class GyroScale {
  public:
    explicit GyroScale(const GyroScaleParams& p = {}) : p_(p) {}
    // One frame: the gyro's and vision's yaw increments over dt (s).
    void add(double dt, double gyro_dyaw, double vision_dyaw);
    // s': the fraction of the gyro's reading that is scale error.
    double scale() const { return scale_; }
    // The gyro's increment with the scale error taken out.
    double correct(double gyro_dyaw) const { return gyro_dyaw * (1.0 - scale_); }

  private:
    void add_chunk();

    GyroScaleParams p_;
    // Time-weighted sums of 1, x, x^2, y, x y, y^2 with x = g / dt, y = (g - v) / dt.
    double s0_ = 0.0, sx_ = 0.0, sxx_ = 0.0, sy_ = 0.0, sxy_ = 0.0, syy_ = 0.0;
    double scale_ = 0.0;
    double chunk_dt_ = 0.0, chunk_gyro_ = 0.0, chunk_vision_ = 0.0;
};

}  // namespace suelo::fusion
