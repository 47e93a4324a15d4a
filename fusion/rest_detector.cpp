#include "fusion/rest_detector.h"

#include <cmath>
#include <cstdio>

namespace suelo::fusion {
namespace {

double stddev(double s, double ss, int n) {
    if (n < 2) return 0.0;
    const double var = (ss - s * s / n) / (n - 1);
    return var > 0 ? std::sqrt(var) : 0.0;
}

}  // namespace

void RestWindow::add(TimeNs t, const double g[3], const double* a) {
    if (count_ == 0) first_t_ = t;
    last_t_ = t;
    for (int i = 0; i < 3; ++i) {
        gs_[i] += g[i];
        gss_[i] += g[i] * g[i];
    }
    if (a) {
        for (int i = 0; i < 3; ++i) {
            as_[i] += a[i];
            ass_[i] += a[i] * a[i];
        }
        ++accel_count_;
    }
    ++count_;
}

void RestWindow::gyro_mean(double out[3]) const {
    for (int i = 0; i < 3; ++i)
        out[i] = count_ ? gs_[i] / count_ : 0.0;
}

void RestWindow::accel_mean(double out[3]) const {
    for (int i = 0; i < 3; ++i)
        out[i] = accel_count_ ? as_[i] / accel_count_ : 0.0;
}

double RestWindow::gyro_std(int i) const {
    return stddev(gs_[i], gss_[i], count_);
}
double RestWindow::accel_std(int i) const {
    return stddev(as_[i], ass_[i], accel_count_);
}

bool RestWindow::at_rest(const RestLimits& lim, char* why, int why_len) const {
    static const char kAxis[3] = {'x', 'y', 'z'};
    for (int i = 0; i < 3; ++i) {
        if (gyro_std(i) > lim.max_gyro_std) {
            if (why)
                std::snprintf(why, why_len, "gyro %c varies by %.2f deg/s (limit %.2f)", kAxis[i],
                              gyro_std(i) * 180 / M_PI, lim.max_gyro_std * 180 / M_PI);
            return false;
        }
        if (accel_count_ > 1 && accel_std(i) > lim.max_accel_std) {
            if (why)
                std::snprintf(why, why_len, "accelerometer %c varies by %.3f m/s^2 (limit %.3f)",
                              kAxis[i], accel_std(i), lim.max_accel_std);
            return false;
        }
    }
    return true;
}

void RestWindow::clear() {
    count_ = accel_count_ = 0;
    for (int i = 0; i < 3; ++i)
        gs_[i] = gss_[i] = as_[i] = ass_[i] = 0.0;
}

}  // namespace suelo::fusion
