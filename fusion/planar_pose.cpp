#include "fusion/planar_pose.h"

#include <cmath>

namespace suelo::fusion {

void PlanarPose::apply(hal::TimeNs t, double dx, double dy, double dyaw, int inliers, bool valid) {
    pose_.t = t;
    pose_.inliers = inliers;
    pose_.valid_increment = valid;
    if (!valid) ++invalid_;
    // The SE(2) increment is exact in the previous body frame: position
    // moves by R(yaw_prev) t, heading by dyaw.
    const double c = std::cos(pose_.yaw), s = std::sin(pose_.yaw);
    pose_.x += c * dx - s * dy;
    pose_.y += s * dx + c * dy;
    pose_.yaw += dyaw;
    pose_.qx = 0.0;
    pose_.qy = 0.0;
    pose_.qz = std::sin(0.5 * pose_.yaw);
    pose_.qw = std::cos(0.5 * pose_.yaw);
}

}  // namespace suelo::fusion
