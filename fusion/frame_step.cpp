#include "fusion/frame_step.h"

#include <cmath>

namespace suelo::fusion {
namespace {

double heading_increment(const FrameStepParams& p, HeadingFusion& heading, const VisionStep& v,
                         const InertialStep& imu) {
    const bool has_gyro = !std::isnan(imu.gyro_dyaw);
    const bool moved = v.valid || v.predicted;
    switch (p.heading) {
        case HeadingSource::kFused:
            // Over a gap in the frames (a camera stall) the wide search's
            // match counts as any other when it kept most of its patches;
            // a weak one (a few patches, a repetitive floor's wrong period)
            // is left out and the gyro bridges the gap alone. The gyro's
            // samples are stamped when read, up to a sample period late:
            // frame to frame that cancels, across a gap it does not.
            return heading.step(imu.dt, has_gyro, imu.gyro_dyaw,
                                v.valid && (!v.after_gap || v.gap_supported), v.dyaw);
        case HeadingSource::kFiltered:
            return heading.step_filtered(imu.dt, has_gyro, imu.gyro_dyaw,
                                         v.valid && (!v.after_gap || v.gap_supported), v.dyaw,
                                         KeyframeRotation{v.keyframe, v.key_yaw, v.key_yaw_var});
        case HeadingSource::kGyro:
            return has_gyro ? imu.gyro_dyaw : (moved ? v.dyaw : 0.0);
        case HeadingSource::kVision:
            return moved ? v.dyaw : 0.0;
        case HeadingSource::kThesis:
            return imu.have_thesis ? imu.thesis_yaw - imu.prev_thesis_yaw : 0.0;
    }
    return 0.0;
}

}  // namespace

FrameStep frame_step(const FrameStepParams& p, HeadingFusion& heading, const VisionStep& v,
                     const InertialStep& imu) {
    FrameStep s;
    s.dx = v.dx;
    s.dy = v.dy;
    s.dyaw = heading_increment(p, heading, v, imu);
    if (v.predicted) {
        // dx, dy: the motion model's
    } else if (!v.valid) {
        s.dx = s.dy = 0.0;
    } else if (p.tilt_compensation && imu.have_angles) {
        // Pitching nose-down by d (about +y) turns the camera backwards and
        // the floor seems to move forward: the fit reads -h d of motion in
        // x. Rolling by d about +x reads +h d in y.
        const double h = p.camera_height_m;
        s.dx += h * (imu.angles.y - imu.prev_angles.y);
        s.dy -= h * (imu.angles.x - imu.prev_angles.x);
    }
    if (p.rotation_gate && !std::isnan(imu.gyro_dyaw)) {
        // Sec. 5.4: no translation while turning faster than the gate.
        if (imu.dt > 0 && std::fabs(imu.gyro_dyaw / imu.dt) * 180.0 / M_PI > p.rotation_gate_dps) {
            s.dx = s.dy = 0.0;
            s.gated = true;
        }
    }
    return s;
}

}  // namespace suelo::fusion
