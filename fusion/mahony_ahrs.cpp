#include "fusion/mahony_ahrs.h"

#include "base/rotation.h"

#include <cmath>

namespace suelo::fusion {
namespace {

double norm3(const double v[3]) {
    return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

void cross(const double a[3], const double b[3], double out[3]) {
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

}  // namespace

void MahonyAhrs::rotate_to_world(const double v[3], double out[3]) const {
    const double w = q_[0], x = q_[1], y = q_[2], z = q_[3];
    out[0] =
        (1 - 2 * (y * y + z * z)) * v[0] + 2 * (x * y - w * z) * v[1] + 2 * (x * z + w * y) * v[2];
    out[1] =
        2 * (x * y + w * z) * v[0] + (1 - 2 * (x * x + z * z)) * v[1] + 2 * (y * z - w * x) * v[2];
    out[2] =
        2 * (x * z - w * y) * v[0] + 2 * (y * z + w * x) * v[1] + (1 - 2 * (x * x + y * y)) * v[2];
}

void MahonyAhrs::rotate_to_body(const double v[3], double out[3]) const {
    const double w = q_[0], x = q_[1], y = q_[2], z = q_[3];
    out[0] =
        (1 - 2 * (y * y + z * z)) * v[0] + 2 * (x * y + w * z) * v[1] + 2 * (x * z - w * y) * v[2];
    out[1] =
        2 * (x * y - w * z) * v[0] + (1 - 2 * (x * x + z * z)) * v[1] + 2 * (y * z + w * x) * v[2];
    out[2] =
        2 * (x * z + w * y) * v[0] + 2 * (y * z - w * x) * v[1] + (1 - 2 * (x * x + y * y)) * v[2];
}

void MahonyAhrs::init(const double a[3], const double* m, const double gyro_bias[3]) {
    const double roll = std::atan2(a[1], a[2]);
    const double pitch = std::atan2(-a[0], std::sqrt(a[1] * a[1] + a[2] * a[2]));
    const double cr = std::cos(roll / 2), sr = std::sin(roll / 2);
    const double cp = std::cos(pitch / 2), sp = std::sin(pitch / 2);
    q_[0] = cp * cr;  // yaw 0: qy(pitch) * qx(roll)
    q_[1] = cp * sr;
    q_[2] = sp * cr;
    q_[3] = -sp * sr;
    for (int i = 0; i < 3; ++i)
        bias_[i] = gyro_bias[i];
    if (m && norm3(m) > 1e-6) {
        double w[3];
        rotate_to_world(m, w);
        mag_ref_norm_ = norm3(w);
        mag_ref_heading_ = std::atan2(w[1], w[0]);
        mag_ref_incl_ = std::atan2(w[2], std::hypot(w[0], w[1]));
        have_mag_ref_ = true;
    }
    init_ = true;
}

void MahonyAhrs::add_gravity_error(const double a[3], double e[3]) const {
    const double an = norm3(a);
    if (!(std::fabs(an - 9.80665) < p_.accel_norm_tol * 9.80665)) return;  // accelerating
    const double up_w[3] = {0, 0, 1};
    double v[3], am[3] = {a[0] / an, a[1] / an, a[2] / an}, ea[3];
    rotate_to_body(up_w, v);
    cross(am, v, ea);
    for (int i = 0; i < 3; ++i)
        e[i] += p_.kp * ea[i];
}

void MahonyAhrs::add_mag_error(const double m[3], double e[3]) {
    const double mn = norm3(m);
    double w[3];
    rotate_to_world(m, w);
    const double incl = std::atan2(w[2], std::hypot(w[0], w[1]));
    if (!(std::fabs(mn - mag_ref_norm_) < p_.mag_norm_tol * mag_ref_norm_ &&
          std::fabs(incl - mag_ref_incl_) < p_.mag_incl_tol)) {
        ++mag_rejected_;
        return;
    }
    // Heading error in the world frame, about the vertical.
    const double d = std::atan2(w[1], w[0]) - mag_ref_heading_;
    const double err = std::atan2(std::sin(d), std::cos(d));
    const double up_w[3] = {0, 0, 1};
    double up_b[3];
    rotate_to_body(up_w, up_b);
    for (int i = 0; i < 3; ++i)
        e[i] += p_.kp_mag * (-err) * up_b[i];
    ++mag_used_;
}

// q += 0.5 q (x) (0, w) dt, normalized.
void MahonyAhrs::integrate(double dt, const double w[3]) {
    const double qw = q_[0], qx = q_[1], qy = q_[2], qz = q_[3];
    q_[0] += 0.5 * dt * (-qx * w[0] - qy * w[1] - qz * w[2]);
    q_[1] += 0.5 * dt * (qw * w[0] + qy * w[2] - qz * w[1]);
    q_[2] += 0.5 * dt * (qw * w[1] - qx * w[2] + qz * w[0]);
    q_[3] += 0.5 * dt * (qw * w[2] + qx * w[1] - qy * w[0]);
    const double n = std::sqrt(q_[0] * q_[0] + q_[1] * q_[1] + q_[2] * q_[2] + q_[3] * q_[3]);
    for (double& c : q_)
        c /= n;
}

void MahonyAhrs::update(double dt, const double gyro[3], const double* a, const double* m,
                        bool still) {
    if (!init_ || dt <= 0) return;
    double e[3] = {0, 0, 0};
    if (a) add_gravity_error(a, e);
    if (m && have_mag_ref_) add_mag_error(m, e);
    double w[3];
    bool sat = false;
    for (int i = 0; i < 3; ++i) {
        sat |= std::fabs(gyro[i]) >= 0.99 * p_.gyro_limit;
        w[i] = gyro[i] - bias_[i];
    }
    if (sat) ++saturated_;  // the rate is clipped: the gravity/mag feedback has to catch up
    if (still) {
        for (int i = 0; i < 3; ++i) {
            bias_[i] += std::fmin(1.0, 2.0 * dt) * (gyro[i] - bias_[i]);
            w[i] = 0.0;
        }
    } else if (!sat) {  // a clipped rate's error is no bias of the gyro's
        for (int i = 0; i < 3; ++i)
            bias_[i] -= p_.ki * e[i] * dt;
    }
    for (int i = 0; i < 3; ++i)
        w[i] += e[i];
    integrate(dt, w);
}

double MahonyAhrs::roll() const {
    return roll_of(Quaternion{q_[0], q_[1], q_[2], q_[3]});
}
double MahonyAhrs::pitch() const {
    return pitch_of(Quaternion{q_[0], q_[1], q_[2], q_[3]});
}
double MahonyAhrs::yaw() const {
    return yaw_of(Quaternion{q_[0], q_[1], q_[2], q_[3]});
}

}  // namespace suelo::fusion
