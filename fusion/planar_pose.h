// Pose composition (thesis Sec. 5.4, Eq. 5.45) for a robot on a floor:
// rotation from the heading source, translation accumulated from the
// vision increments rotated into the world frame (world = start pose, x
// forward at start, z up). Carries a quality figure (inliers of the last
// increment, count of frames without a valid increment).
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

#include "base/time.h"

namespace suelo::fusion {

// Why a pose is less than a measured one (PoseSample::flags), for the
// status line and ODOMETRY's quality.
enum PoseFlag : uint8_t {
    kPoseLost = 1,        // no motion measured and nothing stood in
    kPosePredicted = 2,   // the motion model bridged a stall or a lost view
    kPoseAfterGap = 4,    // measured across a gap in the frames (a stall)
    kPoseLowTexture = 8,  // measured with few inliers
    kPoseLightStep = 16,  // measured across a light step
    kPoseGyroOnly = 32,   // no frame: the last frame's pose turned by the gyro since (a
                          // camera outage); not a frame's pose, so not in trajectory files
};

struct PoseSample {
    TimeNs t = 0;
    double x = 0, y = 0, z = 0;  // metres, world
    double yaw = 0;              // rad
    double qx = 0, qy = 0, qz = 0, qw = 1;
    int inliers = 0;
    bool valid_increment = false;
    uint8_t flags = 0;  // PoseFlag bits of the last increment
    // World-frame velocity from the frames' increments (smoothed over about
    // 30 ms); NaN before the second frame and while lost.
    double vx = NAN, vy = NAN, yaw_rate = NAN;  // m/s, m/s, rad/s
    // The floor map's estimate: this pose corrected by the map's newest
    // closure (firmware/pipeline/map_feed.h); `mapped` false without one.
    bool mapped = false;
    double map_x = 0, map_y = 0, map_yaw = 0;
    uint8_t map_resets = 0;  // corrections so far that moved the map pose
};

class PlanarPose {
  public:
    // The first frame: the pose is the origin at time t.
    void start(TimeNs t) { pose_.t = t; }
    // Applies one frame's increment: translation (dx, dy) in the previous
    // body frame and the heading change dyaw (an exact SE(2) composition).
    void apply(TimeNs t, double dx, double dy, double dyaw, int inliers, bool valid,
               uint8_t flags = 0);
    // Roll and pitch of the chassis (rad, from the tilt filter) for the
    // pose's rotation R = Rz(yaw) Ry(pitch) Rx(roll), thesis Eq. 5.45. The
    // translation stays in the floor plane.
    void set_tilt(double roll, double pitch);
    const PoseSample& pose() const { return pose_; }
    // The pose at time t had it turned by dyaw since the last frame and not
    // moved (a camera outage, heading from the gyro): flagged kPoseGyroOnly,
    // velocity unknown. The pose itself is left as it is.
    PoseSample turned(TimeNs t, double dyaw) const;
    uint64_t invalid_increments() const { return invalid_; }

  private:
    void update_quaternion();
    void update_velocity(double dt, double dx_w, double dy_w, double dyaw);
    void lose_velocity();

    PoseSample pose_;
    double roll_ = 0, pitch_ = 0;
    uint64_t invalid_ = 0;
    std::array<double, 4> avg_{};  // the velocity's averages: dx, dy, dyaw (world), dt
};

}  // namespace suelo::fusion
