#include "fusion/scale_check.h"

#include <cmath>

namespace suelo::fusion {

bool ScaleCheck::off() const {
    const double e = std::fabs(ratio_ - 1.0);
    return judged_ && e > p_.tolerance && e > 2 * sd_;
}

// Both velocities as means over the last smooth_s: vision's distance over
// it, the accelerometer's velocity averaged over its frames.
bool ScaleCheck::boxed(double& v_vision, double& v_accel) const {
    const int n = static_cast<int>(ring_.size());
    const Sample& now = ring_[(head_ + n - 1) % n];
    double sum = 0;
    int k = 0;
    for (; k < count_; ++k) {
        const Sample& s = ring_[(head_ + n - 1 - k) % n];
        sum += s.v;
        if (now.t - s.t >= p_.smooth_s) break;
    }
    if (k == count_) return false;  // not smooth_s of frames yet
    const Sample& old = ring_[(head_ + n - 1 - k) % n];
    v_vision = (now.x - old.x) / (now.t - old.t);
    v_accel = sum / (k + 1);
    return true;
}

void ScaleCheck::add_chunk(double x, double y, double w) {
    const double f = std::exp(-p_.chunk_s / p_.time_constant_s);
    sw_ = f * sw_ + w;
    sx_ = f * sx_ + w * x;
    sy_ = f * sy_ + w * y;
    sxx_ = f * sxx_ + w * x * x;
    sxy_ = f * sxy_ + w * x * y;
    syy_ = f * syy_ + w * y * y;
    n_ = f * n_ + 1;
    const double vx = sxx_ - sx_ * sx_ / sw_;  // the spread of the regressor about its mean
    if (n_ < 4 || vx <= 0) return;
    const double k = (sxy_ - sx_ * sy_ / sw_) / vx;
    const double c = (sy_ - k * sx_) / sw_;
    const double sse =
        syy_ - 2 * k * sxy_ - 2 * c * sy_ + k * k * sxx_ + 2 * k * c * sx_ + c * c * sw_;
    ratio_ = k;
    sd_ = std::sqrt(std::fmax(0.0, sse) / (n_ - 2) / vx);
    judged_ = vx >= p_.min_excitation;
}

void ScaleCheck::add(double t, double vision_dx, double accel_velocity) {
    if (!std::isfinite(vision_dx) || !std::isfinite(accel_velocity)) return;
    x_ += vision_dx;
    const int n = static_cast<int>(ring_.size());
    ring_[head_] = {t, x_, accel_velocity};
    head_ = (head_ + 1) % n;
    if (count_ < n) ++count_;
    double vv, va;
    if (!boxed(vv, va)) return;
    if (chunk_t_ < 0) {
        chunk_t_ = t, chunk_vv_ = vv, chunk_va_ = va;
        return;
    }
    if (t - chunk_t_ < p_.chunk_s) return;
    add_chunk(va - chunk_va_, vv - chunk_vv_, 1.0);
    chunk_t_ = t, chunk_vv_ = vv, chunk_va_ = va;
}

}  // namespace suelo::fusion
