#include "fusion/planar_pose.h"

#include <cmath>

#include "base/rotation.h"
#include "base/se2.h"

namespace suelo::fusion {

void PlanarPose::apply(TimeNs t, double dx, double dy, double dyaw, int inliers, bool valid,
                       uint8_t flags) {
    const double dt = 1e-9 * static_cast<double>(t - pose_.t);
    const double x0 = pose_.x, y0 = pose_.y;
    pose_.t = t;
    pose_.flags = flags;
    pose_.inliers = inliers;
    pose_.valid_increment = valid;
    if (!valid) ++invalid_;
    // The SE(2) increment is exact in the previous body frame.
    compose_se2(pose_.x, pose_.y, pose_.yaw, dx, dy, dyaw);
    update_quaternion();
    if (valid || (flags & kPosePredicted))
        update_velocity(dt, pose_.x - x0, pose_.y - y0, dyaw);
    else
        lose_velocity();
}

void PlanarPose::lose_velocity() {
    pose_.vx = pose_.vy = pose_.yaw_rate = NAN;  // unknown
    avg_ = {};
}

void PlanarPose::update_velocity(double dt, double dx_w, double dy_w, double dyaw) {
    if (!(dt > 0)) return;
    // Displacement and time averaged alike over ~30 ms, weighted by their
    // interval, and divided: a frame's increment alone is noisy, and an
    // interval of almost nothing weighs almost nothing.
    const double a = 1.0 - std::exp(-dt / 0.03);
    avg_[0] += a * (dx_w - avg_[0]);
    avg_[1] += a * (dy_w - avg_[1]);
    avg_[2] += a * (dyaw - avg_[2]);
    avg_[3] += a * (dt - avg_[3]);
    pose_.vx = avg_[0] / avg_[3];
    pose_.vy = avg_[1] / avg_[3];
    pose_.yaw_rate = avg_[2] / avg_[3];
}

void PlanarPose::set_tilt(double roll, double pitch) {
    roll_ = roll;
    pitch_ = pitch;
    update_quaternion();
}

PoseSample PlanarPose::turned(TimeNs t, double dyaw) const {
    PoseSample p = pose_;
    p.t = t;
    p.yaw = std::remainder(pose_.yaw + dyaw, 2 * M_PI);
    const Quaternion q = quaternion_from_euler(roll_, pitch_, p.yaw);
    p.qw = q.w;
    p.qx = q.x;
    p.qy = q.y;
    p.qz = q.z;
    p.inliers = 0;
    p.valid_increment = false;
    p.flags = kPoseGyroOnly;
    p.vx = p.vy = p.yaw_rate = NAN;
    p.mapped = false;
    return p;
}

void PlanarPose::update_quaternion() {
    const Quaternion q = quaternion_from_euler(roll_, pitch_, pose_.yaw);
    pose_.qw = q.w;
    pose_.qx = q.x;
    pose_.qy = q.y;
    pose_.qz = q.z;
}

}  // namespace suelo::fusion
