// The metric scale checked against the accelerometer at run time. Vision's
// metres come from camera.height_above_floor_m: a new wheel or a bent mount
// changes the height, and every distance with it, without any other sign
// (a scale error still closes a loop). The accelerometer measures the same
// forward velocity changes in its own metres: over chunks of `chunk_s`, the
// change of vision's forward velocity against the change of the integrated
// forward specific force (both box-filtered over `smooth_s`, so both are
// the same mean), fitted by least squares with an intercept (the
// accelerometer's residual bias) and a forgetting time. The slope is
// vision's metres per true metre: 1.03 when the height is set 3 % high.
// Judged only once the robot has sped up and slowed down enough
// (`min_excitation`), and flagged when the slope is off by more than
// `tolerance` and by more than two standard errors. Pure computation, no
// allocation.
#pragma once

#include <array>

namespace suelo::fusion {

struct ScaleCheckParams {
    double chunk_s = 0.5;
    double smooth_s = 0.1;
    double time_constant_s = 300.0;
    double min_excitation = 0.03;  // sum of (accelerometer velocity change)^2, (m/s)^2
    double tolerance = 0.03;
};

class ScaleCheck {
  public:
    explicit ScaleCheck(const ScaleCheckParams& p = {}) : p_(p) {}
    // One frame at t (s): vision's forward displacement since the previous
    // frame (m) and the accelerometer's forward specific force integrated
    // to t (m/s, any constant start).
    void add(double t, double vision_dx, double accel_velocity);
    double ratio() const { return ratio_; }  // vision / accelerometer
    double sd() const { return sd_; }
    bool judged() const { return judged_; }
    bool off() const;

  private:
    struct Sample {
        double t, x, v;  // time, vision's forward distance so far, accelerometer's velocity
    };
    bool boxed(double& v_vision, double& v_accel) const;
    void add_chunk(double x, double y, double w);

    ScaleCheckParams p_;
    std::array<Sample, 256> ring_{};
    int head_ = 0, count_ = 0;
    double x_ = 0;  // vision's forward distance so far
    double chunk_t_ = -1, chunk_vv_ = 0, chunk_va_ = 0;
    double sw_ = 0, sx_ = 0, sy_ = 0, sxx_ = 0, sxy_ = 0, syy_ = 0, n_ = 0;
    double ratio_ = 1.0, sd_ = 0;
    bool judged_ = false;
};

}  // namespace suelo::fusion
