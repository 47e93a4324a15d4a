// Heading from the gyro and the vision rotation together. The gyro's
// increments are smooth but drift with its bias; vision's are unbiased but
// noisier and fail on poor texture. Per frame:
//   g' = g - b * dt                       (gyro increment, bias-corrected)
//   dyaw = (1 - w) g' + w v               (w: vision weight, when v is valid)
//   b += (dt / tau) ((g - v) / dt - b)    (bias tracks the discrepancy rate)
// With no valid vision the gyro carries on alone, corrected by the bias
// learned while driving straight (a turn's discrepancy is scale, not bias);
// with no gyro, vision alone. The gyro's scale error is learned where vision
// is trusted (GyroScale) and taken out of g first. Pure computation.
#pragma once

#include <cstdint>

#include "fusion/gyro_scale.h"
#include "fusion/heading_filter.h"

namespace suelo::fusion {

struct HeadingFusionParams {
    double vision_weight = 0.6;        // w
    double bias_time_constant_s = 3;   // tau
    double straight_rate_rps = 0.175;  // below this yaw rate (10 deg/s) the robot drives straight
    bool estimate_scale = true;
    GyroScaleParams scale;
    HeadingFilterParams filter;  // step_filtered()
};

// Vision's rotation from its keyframe (HeadingFilter::step).
struct KeyframeRotation {
    uint64_t keyframe = 0;  // the keyframe's number
    double yaw = 0;         // rad
    double variance = 0;    // rad^2 (0: unknown, the filter's floor alone)
};

class HeadingFusion {
  public:
    explicit HeadingFusion(const HeadingFusionParams& p)
        : p_(p), scale_(p.scale), filter_(p.filter) {}
    // gyro_dyaw / vision_dyaw: increments over the frame interval dt (s);
    // pass has_* = false for a missing one. Returns the fused increment.
    double step(double dt, bool has_gyro, double gyro_dyaw, bool has_vision, double vision_dyaw);
    // The same with the heading from HeadingFilter: vision's rotation from
    // its keyframe, not frame by frame (the gyro's scale and the bias that
    // bridges a gap are learned as in step()).
    double step_filtered(double dt, bool has_gyro, double gyro_dyaw, bool has_vision,
                         double vision_dyaw, const KeyframeRotation& key);
    // What step() would return for a gyro increment without vision, with
    // nothing learned from it (a pose between frames, in an outage).
    double bridge(double dt, double raw_gyro_dyaw) const {
        return scale_.correct(raw_gyro_dyaw) - straight_bias_ * dt;
    }
    double bias() const { return bias_; }
    double straight_bias() const { return straight_bias_; }  // what bridges a gap
    double gyro_scale() const { return scale_.scale(); }     // s' (GyroScale)

  private:
    double learn(double dt, double raw_g, bool has_vision, double v);

    HeadingFusionParams p_;
    double bias_ = 0.0;           // residual gyro bias, rad/s
    double straight_bias_ = 0.0;  // the same, learned driving straight only
    GyroScale scale_;
    HeadingFilter filter_;
};

}  // namespace suelo::fusion
