#include "fusion/heading_filter.h"

#include <cmath>

namespace suelo::fusion {

HeadingFilter::HeadingFilter(const HeadingFilterParams& p) : p_(p) {
    P_[1][1] = p.initial_bias_sigma * p.initial_bias_sigma;
}

// The keyframe's yaw := the yaw now: row and column 2 copy row and column 0.
void HeadingFilter::keyframe(uint64_t key) {
    if (key == key_) return;
    key_ = key;
    x_[2] = x_[0];
    for (int i = 0; i < 3; ++i)
        P_[i][2] = P_[2][i] = P_[i][0];
    P_[2][2] = P_[0][0];
}

// yaw += g - b dt: F = [1 -dt 0; 0 1 0; 0 0 1].
void HeadingFilter::predict(double dt, double gyro_dyaw) {
    x_[0] += gyro_dyaw - x_[1] * dt;
    // F P F' computed in place: row 0 becomes row 0 - dt row 1, then
    // column 0 likewise.
    for (int j = 0; j < 3; ++j)
        P_[0][j] -= dt * P_[1][j];
    for (int i = 0; i < 3; ++i)
        P_[i][0] -= dt * P_[i][1];
    P_[0][0] += p_.gyro_noise * p_.gyro_noise * dt;
    P_[1][1] += p_.bias_walk * p_.bias_walk * dt;
}

// z = yaw - key_yaw: H = [1 0 -1].
void HeadingFilter::update(double z, double r) {
    const double innovation = std::remainder(z - (x_[0] - x_[2]), 2 * M_PI);
    double hp[3];  // H P
    for (int j = 0; j < 3; ++j)
        hp[j] = P_[0][j] - P_[2][j];
    const double s = hp[0] - hp[2] + r;  // H P H' + R
    if (!(s > 0)) return;
    // A rotation further than gate sigmas from the prediction is an outlier
    // of the fit (a patch set pulled by a joint or a reflection), not
    // information: taken, its error would also teach the bias a wrong rate.
    if (innovation * innovation > p_.gate * p_.gate * s) {
        ++rejected_;
        return;
    }
    double k[3];
    for (int i = 0; i < 3; ++i)
        k[i] = hp[i] / s;  // P H' / S (P symmetric)
    for (int i = 0; i < 3; ++i) {
        x_[i] += k[i] * innovation;
        for (int j = 0; j < 3; ++j)
            P_[i][j] -= k[i] * hp[j];
    }
}

double HeadingFilter::step(double dt, double gyro_dyaw, bool has_vision, double key_yaw,
                           double key_var) {
    const double before = x_[0];
    if (dt > 0) predict(dt, gyro_dyaw);
    if (has_vision) {
        const double floor = p_.vision_floor;
        update(key_yaw, (key_var > 0 ? key_var : 0.0) + floor * floor);
    }
    return x_[0] - before;
}

double HeadingFilter::yaw_sigma() const {
    return std::sqrt(P_[0][0] > 0 ? P_[0][0] : 0.0);
}

}  // namespace suelo::fusion
