#include "fusion/gyro_integrator.h"

#include <cmath>

namespace suelo::fusion {
namespace {

void accel_tilt(const double a[3], double& roll, double& pitch) {
    roll = std::atan2(a[1], a[2]);
    pitch = std::atan2(-a[0], std::sqrt(a[1] * a[1] + a[2] * a[2]));
}

}  // namespace

void GyroIntegrator::add(hal::TimeNs t, const double rate[3], const double* accel) {
    if (t <= last_t_) {
        ++out_of_order_;
        return;
    }
    if (!calibrated_) {
        for (int i = 0; i < 3; ++i) {
            calib_sum_[i] += rate[i];
            if (accel) calib_acc_[i] += accel[i];
        }
        if (++calib_seen_ >= calib_n_) {
            for (int i = 0; i < 3; ++i) {
                bias_[i] = calib_sum_[i] / calib_seen_;
                last_rate_[i] = rate[i] - bias_[i];
                calib_acc_[i] /= calib_seen_;
            }
            if (accel) accel_tilt(calib_acc_, rest_roll_, rest_pitch_);
            calibrated_ = true;
            hist_[head_] = Entry{t, angles_};
            head_ = (head_ + 1) % kHist;
            count_ = 1;
        }
        last_t_ = t;
        return;
    }
    const double dt = static_cast<double>(t - last_t_) * 1e-9;
    double r[3];
    for (int i = 0; i < 3; ++i)
        r[i] = rate[i] - bias_[i];
    angles_.x += 0.5 * (r[0] + last_rate_[0]) * dt;  // trapezoid
    angles_.y += 0.5 * (r[1] + last_rate_[1]) * dt;
    angles_.z += 0.5 * (r[2] + last_rate_[2]) * dt;
    if (accel && tilt_tau_ > 0) {
        double roll, pitch;
        accel_tilt(accel, roll, pitch);
        const double k = dt / (tilt_tau_ + dt);
        angles_.x += k * ((roll - rest_roll_) - angles_.x);
        angles_.y += k * ((pitch - rest_pitch_) - angles_.y);
    }
    for (int i = 0; i < 3; ++i)
        last_rate_[i] = r[i];
    last_t_ = t;
    hist_[head_] = Entry{t, angles_};
    head_ = (head_ + 1) % kHist;
    if (count_ < kHist) ++count_;
}

bool GyroIntegrator::angles_at(hal::TimeNs t, BodyAngles& out) const {
    if (!calibrated_ || count_ == 0) return false;
    const int oldest = (head_ + kHist - count_) % kHist;
    const int newest = (head_ + kHist - 1) % kHist;
    if (t <= hist_[oldest].t) {
        out = hist_[oldest].a;
        return true;
    }
    if (t >= hist_[newest].t) {
        out = hist_[newest].a;
        return true;
    }
    // Newest first: frames ask about the recent past.
    for (int k = 1; k < count_; ++k) {
        const Entry& a = hist_[(newest + kHist - k) % kHist];
        const Entry& b = hist_[(newest + kHist - k + 1) % kHist];
        if (t >= a.t) {
            const double f = static_cast<double>(t - a.t) / static_cast<double>(b.t - a.t);
            out.x = a.a.x + f * (b.a.x - a.a.x);
            out.y = a.a.y + f * (b.a.y - a.a.y);
            out.z = a.a.z + f * (b.a.z - a.a.z);
            return true;
        }
    }
    out = hist_[oldest].a;
    return true;
}

}  // namespace suelo::fusion
