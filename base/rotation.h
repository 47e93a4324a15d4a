// Attitude conversions, one place for all: a unit quaternion and the Euler
// angles of q = qz(yaw) * qy(pitch) * qx(roll) (ZYX, roll about x forward,
// pitch about y left, yaw about z up; radians). Pure and header-only.
#pragma once

#include <cmath>

namespace suelo {

struct Quaternion {
    double w = 1, x = 0, y = 0, z = 0;
};

inline Quaternion quaternion_from_euler(double roll, double pitch, double yaw) {
    const double cy = std::cos(0.5 * yaw), sy = std::sin(0.5 * yaw);
    const double cp = std::cos(0.5 * pitch), sp = std::sin(0.5 * pitch);
    const double cr = std::cos(0.5 * roll), sr = std::sin(0.5 * roll);
    Quaternion q;
    q.w = cy * cp * cr + sy * sp * sr;
    q.x = cy * cp * sr - sy * sp * cr;
    q.y = cy * sp * cr + sy * cp * sr;
    q.z = sy * cp * cr - cy * sp * sr;
    return q;
}

// A rotation about z alone (exact zeros in x and y).
inline Quaternion quaternion_from_yaw(double yaw) {
    Quaternion q;
    q.w = std::cos(0.5 * yaw);
    q.z = std::sin(0.5 * yaw);
    return q;
}

inline double roll_of(const Quaternion& q) {
    return std::atan2(2 * (q.w * q.x + q.y * q.z), 1 - 2 * (q.x * q.x + q.y * q.y));
}

// Clamped: rounding may put |sin(pitch)| a hair above 1.
inline double pitch_of(const Quaternion& q) {
    const double s = 2 * (q.w * q.y - q.z * q.x);
    return std::asin(s > 1 ? 1 : (s < -1 ? -1 : s));
}

inline double yaw_of(const Quaternion& q) {
    return std::atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z));
}

}  // namespace suelo
