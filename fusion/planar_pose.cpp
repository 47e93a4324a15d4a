#include "fusion/planar_pose.h"

#include <cmath>

namespace suelo::fusion {

void PlanarPose::apply(TimeNs t, double dx, double dy, double dyaw, int inliers, bool valid) {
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
    update_quaternion();
}

void PlanarPose::set_tilt(double roll, double pitch) {
    roll_ = roll;
    pitch_ = pitch;
    update_quaternion();
}

void PlanarPose::update_quaternion() {
    // q = qz(yaw) * qy(pitch) * qx(roll)
    const double cy = std::cos(0.5 * pose_.yaw), sy = std::sin(0.5 * pose_.yaw);
    const double cp = std::cos(0.5 * pitch_), sp = std::sin(0.5 * pitch_);
    const double cr = std::cos(0.5 * roll_), sr = std::sin(0.5 * roll_);
    pose_.qw = cy * cp * cr + sy * sp * sr;
    pose_.qx = cy * cp * sr - sy * sp * cr;
    pose_.qy = cy * sp * cr + sy * cp * sr;
    pose_.qz = sy * cp * cr - cy * sp * sr;
}

}  // namespace suelo::fusion
