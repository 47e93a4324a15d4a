// The camera's mounting and the IMU's timing, found from a recording of any
// textured floor (suelo calibrate): the vision-only trajectory of the
// camera as the current camera model sees it, and the gyro's z rate.
//   mounting yaw  from straight driving: the camera turned by a on the
//                 robot sees the floor move at -a from where the robot is
//                 heading (the heading is vision's own, which a does not
//                 change);
//   axis offset   from turns in place: the camera then circles the
//                 rotation axis, p(t) = c + R(yaw(t)) u, linear in the
//                 centre c (one per turn) and the offset u;
//   time offset   the IMU stamps minus the camera's: the shift that best
//                 lines up the gyro's yaw increments with vision's over the
//                 same frame pairs (a least-squares fit with the gyro's
//                 scale and bias, scanned and refined by a parabola);
//   gyro scale    that fit's slope: vision's turn is the reference (it has
//                 no scale error: angles in an image need no metric scale);
//   metric scale  with the distance driven straight (summed over the legs
//                 between turns, at rest at each end) against the
//                 trajectory's, after the lever arm of the offset is taken
//                 out.
// Each estimate comes with a standard error from its fit's residuals,
// inflated by the frames its windows overlap (neighbouring residuals are
// not independent). Pure computation.
#pragma once

#include <string>
#include <vector>

namespace suelo::fusion {

struct TrackPoint {
    double t = 0;  // s, camera time (from the first frame)
    double x = 0, y = 0, yaw = 0;
};

struct GyroPoint {
    double t = 0;   // s, the IMU's own stamps (same origin as the track)
    double wz = 0;  // rad/s about body z
};

struct MountCalibrationParams {
    double turn_rate_dps = 8.0;          // above: a frame of a turn in place
    double straight_rate_dps = 1.0;      // below, moving: a frame of straight driving
    double min_speed_mps = 0.008;        // straight driving at least this fast
    double min_duration_s = 8.0;         // shorter recordings are refused
    double min_straight_m = 0.08;        // straight driving the yaw needs
    double min_turn_deg = 300.0;         // turning in place the offset and the timing need
    double max_turn_residual_m = 0.002;  // turns that are not in place are refused
    double max_offset_ms = 100.0;        // time offsets searched: +- this
    int window_frames = 2;               // the yaw increments' half window (frames)
};

struct Estimate {
    double value = 0, sd = 0;  // the estimate and its standard error
};

struct MountCalibration {
    Estimate yaw_deg;              // the camera's yaw on the robot, added to the model's
    Estimate offset_x_m;           // the camera's offset from the axis, body frame, in
    Estimate offset_y_m;           //   the trajectory's units (metres if its scale is right)
    Estimate time_offset_ms;       // IMU stamps minus camera stamps
    Estimate gyro_scale;           // the gyro reads (1 + this) times vision's turn
    double straight_m = 0;         // straight legs' length in the trajectory's units
    double straight_driven_m = 0;  // straight driving the yaw was measured on
    double turned_deg = 0;         // turning in place the offset and timing came from
    double turn_residual_m = 0;    // RMS of the turn-in-place fit
    double duration_s = 0;
    int turns = 0;
    int yaw_legs = 0;  // straight legs the yaw came from
};

// False with `why` (what to record instead) when the recording cannot give
// the estimates: too short, too little straight driving or turning, turns
// that are not in place, no gyro.
bool calibrate_mount(const std::vector<TrackPoint>& track, const std::vector<GyroPoint>& gyro,
                     const MountCalibrationParams& p, MountCalibration& out, std::string& why);

}  // namespace suelo::fusion
