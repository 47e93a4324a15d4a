#include "fusion/gyro_integrator.h"

#include <cmath>

namespace suelo::fusion {
namespace {

void accel_tilt(const double a[3], double& roll, double& pitch) {
    roll = std::atan2(a[1], a[2]);
    pitch = std::atan2(-a[0], std::sqrt(a[1] * a[1] + a[2] * a[2]));
}

}  // namespace

void GyroIntegrator::finish_calibration(const double rate[3]) {
    if (!calib_.at_rest(limits_, refusal_, sizeof refusal_)) {
        ++refusals_;  // the caller reports it: fusion does no I/O
        calib_.clear();
        return;
    }
    calib_.gyro_mean(bias_);
    double acc[3];
    if (calib_.has_accel()) {
        calib_.accel_mean(acc);
        accel_tilt(acc, rest_roll_, rest_pitch_);
        accel_offset_[0] = acc[0];
        accel_offset_[1] = acc[1];
        accel_offset_[2] = acc[2] - 9.80665;
    }
    for (int i = 0; i < 3; ++i)
        last_rate_[i] = rate[i] - bias_[i];
    calibrated_ = true;
}

void GyroIntegrator::zero_rate_update(TimeNs t, const double rate[3], const double* accel) {
    constexpr double kAgree = 1.0 * M_PI / 180.0;   // block mean within 1 deg/s of the bias
    constexpr double kMoving = 1.0 * M_PI / 180.0;  // a sample this far off ends the hold
    if (still_) {
        for (int i = 0; i < 3; ++i)
            if (std::fabs(rate[i] - bias_[i]) > kMoving + 3 * limits_.max_gyro_std) still_ = false;
    }
    zupt_.add(t, rate, accel);
    if (!zupt_.full()) return;
    double mean[3];
    zupt_.gyro_mean(mean);
    bool agree = zupt_.at_rest(limits_, nullptr, 0);
    for (int i = 0; i < 3 && agree; ++i)
        agree = std::fabs(mean[i] - bias_[i]) < kAgree;
    if (agree) {
        for (int i = 0; i < 3; ++i)
            bias_[i] += 0.5 * (mean[i] - bias_[i]);
        still_ = true;
        ++zupts_;
    } else {
        still_ = false;
    }
    zupt_.clear();
}

void GyroIntegrator::add(TimeNs t, const double rate[3], const double* accel) {
    if (t <= last_t_) {
        ++out_of_order_;
        return;
    }
    if (!calibrated_) {
        calib_.add(t, rate, accel);
        last_t_ = t;
        if (calib_.full()) finish_calibration(rate);
        return;
    }
    const double dt = static_cast<double>(t - last_t_) * 1e-9;
    double r[3];
    for (int i = 0; i < 3; ++i)
        r[i] = rate[i] - bias_[i];
    angles_.x += 0.5 * (r[0] + last_rate_[0]) * dt;  // trapezoid
    angles_.y += 0.5 * (r[1] + last_rate_[1]) * dt;
    zero_rate_update(t, rate, accel);
    if (!still_) angles_.z += 0.5 * (r[2] + last_rate_[2]) * dt;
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
}

}  // namespace suelo::fusion
