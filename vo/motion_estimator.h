// Robot motion between two frames from the patch shifts.
//
// Patch centres are mapped from pixels to the floor plane in the robot's
// body frame (x forward, y left, metres): the camera looks straight down
// from height h on the rotation axis, image up = forward, image right =
// right, so X = -(v - cy) h / fy and Y = -(u - cx) h / fx. A floor point P
// seen in the previous frame is seen at Q = R(-theta) (P - t) after the robot
// moved by (t, theta); the fit finds that rigid motion.
//
//  - kSe2 (default): weighted 2-D Procrustes (closed form) with iterative
//    outlier rejection at 3 robust sigmas (MAD), floor 0.25 px.
//  - kMean: the thesis's mean of the shifts (Eq. 5.20), no rotation.
#pragma once

#include "vo/patch_selector.h"
#include "vo/patch_tracker.h"

namespace suelo::vo {

struct CameraGeometry {
    double fx = 500.0, fy = 500.0;  // focal lengths, px
    double cx = 319.5, cy = 239.5;  // principal point, px
    double height_m = 0.05;         // optical centre above the floor
    // Radial-tangential distortion (OpenCV / EuRoC "radial-tangential").
    double k1 = 0.0, k2 = 0.0, p1 = 0.0, p2 = 0.0;
    bool distorted() const { return k1 != 0.0 || k2 != 0.0 || p1 != 0.0 || p2 != 0.0; }
};

// Pixel (u, v) of the distorted image -> ideal pinhole pixel (fixed-point
// iteration of the inverse model, converged to < 1e-6 px for |k1| < 0.3).
void undistort_pixel(const CameraGeometry& cam, double u, double v, double& uu, double& vu);
// The forward model, ideal -> distorted pixel (for tests and rendering).
void distort_pixel(const CameraGeometry& cam, double u, double v, double& ud, double& vd);

enum class MotionModel { kSe2, kMean };

struct FrameMotion {
    double dx = 0.0, dy = 0.0;  // metres, in the previous body frame (x forward, y left)
    double dyaw = 0.0;          // radians, counter-clockwise seen from above
    int tracked = 0;            // patches with a valid track
    int inliers = 0;            // patches the final fit kept
    double rms_px = 0.0;        // residual of the inliers, px
    bool valid = false;
};

FrameMotion estimate_motion(const Patch* patches, const Track* tracks, int n, int patch_size,
                            const CameraGeometry& cam, MotionModel model);

}  // namespace suelo::vo
