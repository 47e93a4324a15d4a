#include "fusion/planar_pose.h"

#include <cmath>

#include "base/rotation.h"
#include "base/se2.h"

namespace suelo::fusion {

void PlanarPose::apply(TimeNs t, double dx, double dy, double dyaw, int inliers, bool valid,
                       uint8_t flags) {
    pose_.t = t;
    pose_.flags = flags;
    pose_.inliers = inliers;
    pose_.valid_increment = valid;
    if (!valid) ++invalid_;
    // The SE(2) increment is exact in the previous body frame.
    compose_se2(pose_.x, pose_.y, pose_.yaw, dx, dy, dyaw);
    update_quaternion();
}

void PlanarPose::set_tilt(double roll, double pitch) {
    roll_ = roll;
    pitch_ = pitch;
    update_quaternion();
}

void PlanarPose::update_quaternion() {
    const Quaternion q = quaternion_from_euler(roll_, pitch_, pose_.yaw);
    pose_.qw = q.w;
    pose_.qx = q.x;
    pose_.qy = q.y;
    pose_.qz = q.z;
}

}  // namespace suelo::fusion
