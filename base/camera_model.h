// The downward camera: pinhole intrinsics, radial-tangential distortion,
// height above the floor, and the camera-to-body transform T_BC (EuRoC's
// T_BS of cam0). Maps pixels to floor points in the body frame (x forward,
// y left, z up, metres) and back; the floor is the plane `height_m` below
// the optical centre.
//
// A value type shared by vo/, the dataset reader and the simulator, so it
// lives in base/ (it was vo/camera_model.h).
//
// The default T_BC is the robot's mounting: image right = robot right,
// image up = robot forward, looking straight down, on the rotation axis.
#pragma once

namespace suelo {

struct CameraGeometry {
    double fx = 500.0, fy = 500.0;  // focal lengths, px
    double cx = 319.5, cy = 239.5;  // principal point, px
    double height_m = 0.05;         // optical centre above the floor
    // Radial-tangential distortion (OpenCV / EuRoC "radial-tangential").
    double k1 = 0.0, k2 = 0.0, p1 = 0.0, p2 = 0.0;
    // Rotation (row-major) and translation of the camera in the body frame.
    double R_bc[9] = {0, -1, 0, -1, 0, 0, 0, 0, -1};
    double t_bc[3] = {0, 0, 0};

    bool distorted() const { return k1 != 0.0 || k2 != 0.0 || p1 != 0.0 || p2 != 0.0; }
    double metres_per_pixel() const { return height_m * 2.0 / (fx + fy); }
};

// Distorted pixel -> ideal pinhole pixel (fixed-point iteration of the
// inverse model; < 1e-6 px for the lenses used).
void undistort_pixel(const CameraGeometry& cam, double u, double v, double& uu, double& vu);
// Ideal pinhole pixel -> distorted pixel (the forward model).
void distort_pixel(const CameraGeometry& cam, double u, double v, double& ud, double& vd);

// Pixel of the (distorted) image -> floor point in the body frame. False when
// the ray does not hit the floor in front of the camera.
bool pixel_to_floor(const CameraGeometry& cam, double u, double v, double& X, double& Y);
// Floor point in the body frame -> pixel of the (distorted) image.
bool floor_to_pixel(const CameraGeometry& cam, double X, double Y, double& u, double& v);

}  // namespace suelo
