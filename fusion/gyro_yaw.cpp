#include "fusion/gyro_yaw.h"

namespace suelo::fusion {

void GyroYaw::add(hal::TimeNs t, double rate_z) {
    if (t <= last_t_) {
        ++out_of_order_;
        return;
    }
    if (!calibrated_) {
        calib_sum_ += rate_z;
        if (++calib_seen_ >= calib_n_) {
            bias_ = calib_sum_ / calib_seen_;
            calibrated_ = true;
            yaw_ = 0.0;
            last_rate_ = rate_z - bias_;
            hist_[head_] = Entry{t, 0.0};
            head_ = (head_ + 1) % kHist;
            count_ = 1;
        }
        last_t_ = t;
        return;
    }
    const double rate = rate_z - bias_;
    yaw_ += 0.5 * (rate + last_rate_) * static_cast<double>(t - last_t_) * 1e-9;  // trapezoid
    last_rate_ = rate;
    last_t_ = t;
    hist_[head_] = Entry{t, yaw_};
    head_ = (head_ + 1) % kHist;
    if (count_ < kHist) ++count_;
}

bool GyroYaw::yaw_at(hal::TimeNs t, double& yaw) const {
    if (!calibrated_ || count_ == 0) return false;
    const int oldest = (head_ + kHist - count_) % kHist;
    const int newest = (head_ + kHist - 1) % kHist;
    if (t <= hist_[oldest].t) {
        yaw = hist_[oldest].yaw;
        return true;
    }
    if (t >= hist_[newest].t) {
        yaw = hist_[newest].yaw;
        return true;
    }
    // Newest first: frames ask about the recent past.
    for (int k = 1; k < count_; ++k) {
        const Entry& a = hist_[(newest + kHist - k) % kHist];
        const Entry& b = hist_[(newest + kHist - k + 1) % kHist];
        if (t >= a.t) {
            const double f = static_cast<double>(t - a.t) / static_cast<double>(b.t - a.t);
            yaw = a.yaw + f * (b.yaw - a.yaw);
            return true;
        }
    }
    yaw = hist_[oldest].yaw;
    return true;
}

}  // namespace suelo::fusion
