// Robot motion between two frames from the patch shifts.
//
// Patch centres (and their tracked positions) are mapped from pixels to the
// floor plane in the robot's body frame (camera_model.h). A floor point P
// seen in the previous frame is seen at Q = R(-theta) (P - t) after the robot
// moved by (t, theta); the fit finds that rigid motion.
//
//  - kSe2 (default): weighted 2-D Procrustes (closed form) with iterative
//    outlier rejection at 3 robust sigmas (MAD), floor 0.25 px.
//  - kMean: the thesis's mean of the shifts (Eq. 5.20), no rotation.
#pragma once

#include <cstdint>

#include "base/camera_model.h"
#include "vo/patch_selector.h"
#include "vo/patch_tracker.h"

namespace suelo::vo {

enum class MotionModel { kSe2, kMean };

struct FrameMotion {
    double dx = 0.0, dy = 0.0;  // metres, in the previous body frame (x forward, y left)
    double dyaw = 0.0;          // radians, counter-clockwise seen from above
    int tracked = 0;            // patches with a valid track
    int inliers = 0;            // patches the final fit kept
    double rms_px = 0.0;        // residual of the inliers, px
    bool valid = false;
    // Not measured: dx, dy, dyaw are the motion model's prediction (the last
    // measured velocity over the time since the previous frame), given when
    // tracking failed after a gap in the frames or a lost view.
    bool predicted = false;
    // Measured across a gap in the frames (a camera stall, dropped frames:
    // more than 2.5 frame intervals), with the wide search: the gyro's
    // rotation over the gap is the better one.
    bool after_gap = false;
    // After a gap: the match kept at least half the inliers the keyframe
    // had tracked before it (a match that weak is left to the gyro).
    bool gap_supported = false;
    bool light_step = false;  // the templates followed a light step (VoParams::min_light_step)
    // The information matrix (inverse covariance) of (dx, dy, dyaw), per m^2
    // and rad^2: the SE(2) fit's Gauss-Newton Hessian over its inliers'
    // residual variance (zero when not measured).
    double info[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
    // The whole-frame estimate (vo/frame_aligner.h) was fused in...
    bool whole_frame = false;
    // ...or stood alone, with the prediction, where the patches had none.
    bool whole_frame_alone = false;
    // The rotation from the keyframe the motion was measured against (rad),
    // and that keyframe's number (VisualOdometry::keyframes() when it was
    // made), given for every frame after the first, measured or not: a new
    // number means a new keyframe, the frame before this one.
    double key_yaw = 0.0;
    uint64_t keyframe = 0;
};

FrameMotion estimate_motion(const Patch* patches, const Track* tracks, int n, int patch_size,
                            const CameraGeometry& cam, MotionModel model);

}  // namespace suelo::vo
