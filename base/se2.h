// Planar (SE(2)) poses and their composition, one place for all: an
// increment measured in the previous body frame moves the position by
// R(yaw) (dx, dy) and the heading by dyaw. Header-only.
#pragma once

#include <cmath>

namespace suelo {

inline void compose_se2(double& x, double& y, double& yaw, double dx, double dy, double dyaw) {
    const double c = std::cos(yaw), s = std::sin(yaw);
    x += c * dx - s * dy;
    y += s * dx + c * dy;
    yaw += dyaw;
}

// A planar rigid motion: translation in the earlier body frame, then yaw.
struct Se2 {
    double x = 0, y = 0, yaw = 0;
};

inline Se2 compose(const Se2& a, const Se2& b) {
    const double c = std::cos(a.yaw), s = std::sin(a.yaw);
    return Se2{a.x + c * b.x - s * b.y, a.y + s * b.x + c * b.y, a.yaw + b.yaw};
}

inline Se2 inverse(const Se2& a) {
    const double c = std::cos(a.yaw), s = std::sin(a.yaw);
    return Se2{-(c * a.x + s * a.y), -(-s * a.x + c * a.y), -a.yaw};
}

// a^-1 b: b seen from a.
inline Se2 between(const Se2& a, const Se2& b) {
    return compose(inverse(a), b);
}

}  // namespace suelo
