#include "fusion/thesis_attitude.h"

#include <cmath>

namespace suelo::fusion {
namespace {

void lowpass(double* y, const double* x, double alpha, bool& primed) {
    for (int i = 0; i < 3; ++i)
        y[i] = primed ? alpha * y[i] + (1.0 - alpha) * x[i] : x[i];
    primed = true;
}

double wrap(double a) {
    return std::atan2(std::sin(a), std::cos(a));
}

}  // namespace

void ThesisAttitude::add_imu(const ImuSample& s) {
    if (calib_seen_ < calib_n_) {  // Eq. 5.22: the mean of the first samples
        for (int i = 0; i < 3; ++i)
            calib_sum_[i] += s.gyro[i];
        if (++calib_seen_ == calib_n_)
            for (int i = 0; i < 3; ++i)
                p_.gyro_bias[i] = calib_sum_[i] / calib_n_;
        return;
    }
    double r[3];
    for (int i = 0; i < 3; ++i)
        r[i] = s.gyro[i] - p_.gyro_bias[i];
    lowpass(rate_, r, p_.pb3, have_rate_);
    if (s.accel_valid) lowpass(acc_, s.accel, p_.pb1, have_acc_);
}

void ThesisAttitude::add_mag(const MagSample& m) {
    double v[3];
    for (int i = 0; i < 3; ++i)
        v[i] = m.field[i] - p_.mag_offset[i];
    lowpass(mag_, v, p_.pb2, have_mag_);
}

void ThesisAttitude::measured(double& roll, double& pitch, double& yaw) const {
    roll = std::atan2(acc_[1], acc_[2]);
    pitch = std::atan2(-acc_[0], std::sqrt(acc_[1] * acc_[1] + acc_[2] * acc_[2]));
    // Level the field: m_level = Ry(pitch) Rx(roll) m_body; then, with the
    // earth field (N, 0, D) in a world frame, m_level = Rz(-yaw) (N, 0, D).
    const double cr = std::cos(roll), sr = std::sin(roll), cp = std::cos(pitch),
                 sp = std::sin(pitch);
    const double y1 = cr * mag_[1] - sr * mag_[2];
    const double z1 = sr * mag_[1] + cr * mag_[2];
    const double x2 = cp * mag_[0] + sp * z1;
    yaw = std::atan2(-y1, x2);
}

void ThesisAttitude::tick(TimeNs t) {
    if (!have_acc_ || !have_rate_) return;
    double roll, pitch, yaw;
    measured(roll, pitch, yaw);
    if (!have_mag_) yaw = 0.0;
    if (!started_) {
        roll0_ = roll;
        pitch0_ = pitch;
        yaw0_ = yaw;
        for (int i = 0; i < 3; ++i)
            last_rate_[i] = rate_[i];
        last_tick_ = t;
        started_ = true;
        att_ = Attitude{t, 0, 0, 0};
        return;
    }
    const double dt = 1e-9 * static_cast<double>(t - last_tick_);
    // Trapezoid over the tick (Eqs. 5.38-5.40), small-angle body rates.
    double d[3];
    for (int i = 0; i < 3; ++i) {
        d[i] = 0.5 * (rate_[i] + last_rate_[i]) * dt;
        last_rate_[i] = rate_[i];
    }
    last_tick_ = t;
    const double fc = p_.fc;
    att_.t = t;
    att_.roll = fc * (att_.roll + d[0]) + (1 - fc) * (roll - roll0_);
    att_.pitch = fc * (att_.pitch + d[1]) + (1 - fc) * (pitch - pitch0_);
    const double gyro_yaw = att_.yaw + d[2];
    if (have_mag_) {
        // Complementary on the circle: blend the wrapped difference.
        const double mag_yaw = wrap(yaw - yaw0_);
        att_.yaw = gyro_yaw + (1 - fc) * wrap(mag_yaw - gyro_yaw);
    } else {
        att_.yaw = gyro_yaw;
    }
}

}  // namespace suelo::fusion
