// One frame's pose increment from what vision and the IMU measured between
// two frames: the heading increment from the configured source (the fused
// gyro and vision, the gyro, vision, or the thesis's filter chain), the floor
// shift less the part a tilt change of the chassis causes, and the thesis's
// rotation gate for the mean-of-shifts model. Pure computation; it takes
// plain values, not vo/'s types.
#pragma once

#include "fusion/gyro_integrator.h"
#include "fusion/heading_fusion.h"

namespace suelo::fusion {

enum class HeadingSource {
    kFused,     // gyro and vision rotation blended frame by frame (fusion/heading_fusion.h)
    kFiltered,  // gyro and vision's keyframe rotation in a Kalman filter (fusion/heading_filter.h)
    kVision,    // the SE(2) fit's rotation (no IMU needed)
    kGyro,      // integrated gyro z alone
    kThesis,    // the thesis's filter chain on the 100 ms tick (fusion/thesis_attitude.h)
};

struct FrameStepParams {
    HeadingSource heading = HeadingSource::kFused;
    bool tilt_compensation = true;
    double camera_height_m = 0.05;  // optical centre above the floor
    // The thesis's mean-of-shifts model: no translation while turning faster
    // than rotation_gate_dps (Sec. 5.4).
    bool rotation_gate = false;
    double rotation_gate_dps = 3.0;
};

// VO's motion between the frames, in the body frame.
struct VisionStep {
    double dx = 0, dy = 0, dyaw = 0;  // m, m, rad
    bool valid = false;               // a measured motion
    bool predicted = false;           // the motion model stood in (a stall)
    bool after_gap = false;           // measured across a gap in the frames (wide search)...
    bool gap_supported = false;       // ...by at least half the keyframe's inliers
    // For kFiltered: the rotation from the keyframe (rad), its variance
    // (rad^2, 0: unknown) and the keyframe's number (a new one: the frame
    // before this one).
    double key_yaw = 0, key_yaw_var = 0;
    uint64_t keyframe = 0;
};

// The IMU's view of the same interval.
struct InertialStep {
    double dt = 0;         // s since the previous frame
    double gyro_dyaw = 0;  // NaN without the gyro
    // The integrated body angles at both frames, when the gyro has both.
    bool have_angles = false;
    BodyAngles angles, prev_angles;
    // The thesis chain's yaw at both frames, when it has started.
    bool have_thesis = false;
    double thesis_yaw = 0, prev_thesis_yaw = 0;
};

struct FrameStep {
    double dx = 0, dy = 0, dyaw = 0;
    bool gated = false;  // the rotation gate zeroed the shift
};

// `heading` carries the fused source's state (its gyro bias) from frame to
// frame; only kFused uses it.
FrameStep frame_step(const FrameStepParams& p, HeadingFusion& heading, const VisionStep& v,
                     const InertialStep& imu);

}  // namespace suelo::fusion
