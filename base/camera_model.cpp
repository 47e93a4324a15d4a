#include "base/camera_model.h"

namespace suelo {

void distort_pixel(const CameraGeometry& c, double u, double v, double& ud, double& vd) {
    const double x = (u - c.cx) / c.fx, y = (v - c.cy) / c.fy;
    const double r2 = x * x + y * y, radial = 1.0 + r2 * (c.k1 + r2 * c.k2);
    const double xd = x * radial + 2.0 * c.p1 * x * y + c.p2 * (r2 + 2.0 * x * x);
    const double yd = y * radial + c.p1 * (r2 + 2.0 * y * y) + 2.0 * c.p2 * x * y;
    ud = xd * c.fx + c.cx;
    vd = yd * c.fy + c.cy;
}

void undistort_pixel(const CameraGeometry& c, double u, double v, double& uu, double& vu) {
    const double xd = (u - c.cx) / c.fx, yd = (v - c.cy) / c.fy;
    double x = xd, y = yd;
    for (int i = 0; i < 20; ++i) {
        const double r2 = x * x + y * y, radial = 1.0 + r2 * (c.k1 + r2 * c.k2);
        const double dx = 2.0 * c.p1 * x * y + c.p2 * (r2 + 2.0 * x * x);
        const double dy = c.p1 * (r2 + 2.0 * y * y) + 2.0 * c.p2 * x * y;
        x = (xd - dx) / radial;
        y = (yd - dy) / radial;
    }
    uu = x * c.fx + c.cx;
    vu = y * c.fy + c.cy;
}

bool pixel_to_floor(const CameraGeometry& c, double u, double v, double& X, double& Y) {
    if (c.distorted()) undistort_pixel(c, u, v, u, v);
    const double xn = (u - c.cx) / c.fx, yn = (v - c.cy) / c.fy;
    const double* R = c.R_bc;
    const double rx = R[0] * xn + R[1] * yn + R[2];
    const double ry = R[3] * xn + R[4] * yn + R[5];
    const double rz = R[6] * xn + R[7] * yn + R[8];
    if (rz >= -1e-9) return false;  // parallel to the floor or looking up
    const double s = c.height_m / -rz;
    X = c.t_bc[0] + s * rx;
    Y = c.t_bc[1] + s * ry;
    return true;
}

bool floor_to_pixel(const CameraGeometry& c, double X, double Y, double& u, double& v) {
    const double* R = c.R_bc;
    const double px = X - c.t_bc[0], py = Y - c.t_bc[1], pz = -c.height_m;
    // Camera coordinates: R^T p.
    const double xc = R[0] * px + R[3] * py + R[6] * pz;
    const double yc = R[1] * px + R[4] * py + R[7] * pz;
    const double zc = R[2] * px + R[5] * py + R[8] * pz;
    if (zc <= 1e-9) return false;
    u = c.fx * xc / zc + c.cx;
    v = c.fy * yc / zc + c.cy;
    if (c.distorted()) distort_pixel(c, u, v, u, v);
    return true;
}

}  // namespace suelo
