#include "fusion/heading_fusion.h"

namespace suelo::fusion {

double HeadingFusion::step(double dt, bool has_gyro, double g, bool has_vision, double v) {
    if (!has_gyro) return has_vision ? v : 0.0;
    const double corrected = g - bias_ * dt;
    if (!has_vision || dt <= 0) return corrected;
    const double k = dt / p_.bias_time_constant_s;
    bias_ += (k < 1.0 ? k : 1.0) * ((g - v) / dt - bias_);
    return (1.0 - p_.vision_weight) * corrected + p_.vision_weight * v;
}

}  // namespace suelo::fusion
