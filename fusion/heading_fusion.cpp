#include "fusion/heading_fusion.h"

#include <algorithm>
#include <cmath>

namespace suelo::fusion {

double HeadingFusion::step(double dt, bool has_gyro, double raw_g, bool has_vision, double v) {
    if (!has_gyro) return has_vision ? v : 0.0;
    const double g = learn(dt, raw_g, has_vision, v);
    // Without vision (a camera stall, a lost view) the gyro carries on
    // alone, corrected by the bias learned driving straight: in a turn the
    // gyro-vision discrepancy is mostly a scale error of either, which b
    // absorbs with the vision weight but which is no bias of the gyro's.
    if (!has_vision || dt <= 0) return g - straight_bias_ * dt;
    const double k = std::min(1.0, dt / p_.bias_time_constant_s);
    const double corrected = g - bias_ * dt;
    bias_ += k * ((g - v) / dt - bias_);
    return (1.0 - p_.vision_weight) * corrected + p_.vision_weight * v;
}

// The gyro's scale against vision, its increment corrected by it, and the
// bias learned driving straight (what bridges a gap): shared by both modes.
double HeadingFusion::learn(double dt, double raw_g, bool has_vision, double v) {
    if (p_.estimate_scale && has_vision) scale_.add(dt, raw_g, v);
    const double g = scale_.correct(raw_g);
    if (!has_vision || dt <= 0) return g;
    const double k = std::min(1.0, dt / p_.bias_time_constant_s);
    if (std::fabs(g) <= p_.straight_rate_rps * dt)
        straight_bias_ += k * ((g - v) / dt - straight_bias_);
    return g;
}

double HeadingFusion::step_filtered(double dt, bool has_gyro, double raw_g, bool has_vision,
                                    double v, const KeyframeRotation& key) {
    if (!has_gyro) return has_vision ? v : 0.0;
    const double g = learn(dt, raw_g, has_vision, v);
    filter_.keyframe(key.keyframe);
    return filter_.step(dt, g, has_vision, key.yaw, key.variance);
}

}  // namespace suelo::fusion
