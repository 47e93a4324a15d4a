#include "fusion/gyro_scale.h"

#include <algorithm>
#include <cmath>

namespace suelo::fusion {

void GyroScale::add(double dt, double gyro_dyaw, double vision_dyaw) {
    if (dt <= 0) return;
    chunk_dt_ += dt;
    chunk_gyro_ += gyro_dyaw;
    chunk_vision_ += vision_dyaw;
    if (chunk_dt_ < p_.chunk_s) return;
    add_chunk();
    chunk_dt_ = chunk_gyro_ = chunk_vision_ = 0.0;
}

// One point (x = g / dt, y = (g - v) / dt) into the weighted sums, and the
// least-squares slope with the prior s' = 0 worth the fit's time of turning
// at prior_rate_rps: it dominates until the robot has turned. The slope is
// then shrunk by two of its standard errors (from the fit's residual), so
// that the noise of a fit with no scale error to find corrects nothing.
void GyroScale::add_chunk() {
    const double dt = chunk_dt_;
    const double keep = std::exp(-dt / p_.time_constant_s);
    const double x = chunk_gyro_ / dt, y = (chunk_gyro_ - chunk_vision_) / dt;
    s0_ = keep * s0_ + dt;
    sx_ = keep * sx_ + dt * x;
    sxx_ = keep * sxx_ + dt * x * x;
    sy_ = keep * sy_ + dt * y;
    sxy_ = keep * sxy_ + dt * x * y;
    syy_ = keep * syy_ + dt * y * y;
    const double spread = sxx_ - sx_ * sx_ / s0_;  // s0 * variance of x
    const double cov = sxy_ - sx_ * sy_ / s0_;
    const double prior = s0_ * p_.prior_rate_rps * p_.prior_rate_rps;
    const double fit = cov / (spread + prior);
    const double residual =
        std::max(0.0, syy_ - sy_ * sy_ / s0_ - 2 * fit * cov + fit * fit * spread);
    // Each point weighs its chunk's time: the slope's variance is the
    // residual's per point over the spread in points.
    const double error = std::sqrt(residual / s0_ * dt / (spread + prior));
    const double shrunk = std::max(0.0, std::fabs(fit) - 2 * error);
    scale_ = std::clamp(std::copysign(shrunk, fit), -p_.max_scale, p_.max_scale);
}

}  // namespace suelo::fusion
