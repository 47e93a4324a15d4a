// Planar (SE(2)) pose composition, one place for all: an increment measured
// in the previous body frame moves the position by R(yaw) (dx, dy) and the
// heading by dyaw. Header-only.
#pragma once

#include <cmath>

namespace suelo {

inline void compose_se2(double& x, double& y, double& yaw, double dx, double dy, double dyaw) {
    const double c = std::cos(yaw), s = std::sin(yaw);
    x += c * dx - s * dy;
    y += s * dx + c * dy;
    yaw += dyaw;
}

}  // namespace suelo
