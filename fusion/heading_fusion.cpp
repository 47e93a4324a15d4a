#include "fusion/heading_fusion.h"

#include <algorithm>
#include <cmath>

namespace suelo::fusion {

double HeadingFusion::step(double dt, bool has_gyro, double raw_g, bool has_vision, double v) {
    if (!has_gyro) return has_vision ? v : 0.0;
    if (p_.estimate_scale && has_vision) scale_.add(dt, raw_g, v);
    const double g = scale_.correct(raw_g);
    // Without vision (a camera stall, a lost view) the gyro carries on
    // alone, corrected by the bias learned driving straight: in a turn the
    // gyro-vision discrepancy is mostly a scale error of either, which b
    // absorbs with the vision weight but which is no bias of the gyro's.
    if (!has_vision || dt <= 0) return g - straight_bias_ * dt;
    const double k = std::min(1.0, dt / p_.bias_time_constant_s);
    const double discrepancy = (g - v) / dt;
    if (std::fabs(g) <= p_.straight_rate_rps * dt)
        straight_bias_ += k * (discrepancy - straight_bias_);
    const double corrected = g - bias_ * dt;
    bias_ += k * (discrepancy - bias_);
    return (1.0 - p_.vision_weight) * corrected + p_.vision_weight * v;
}

}  // namespace suelo::fusion
