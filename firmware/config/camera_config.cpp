#include "firmware/config/camera_config.h"

#include <cmath>

namespace suelo {
namespace {

void multiply3(const double* a, const double* b, double* out) {  // row-major 3x3
    for (int r = 0; r < 3; ++r)
        for (int k = 0; k < 3; ++k) {
            double v = 0;
            for (int j = 0; j < 3; ++j)
                v += a[r * 3 + j] * b[j * 3 + k];
            out[r * 3 + k] = v;
        }
}

}  // namespace

CameraGeometry camera_from_config(const Config& cfg) {
    const Config::Camera& c = cfg.camera;
    CameraGeometry g;
    g.fx = c.fx;
    g.fy = c.fy;
    g.cx = c.cx;
    g.cy = c.cy;
    g.k1 = c.k1;
    g.k2 = c.k2;
    g.p1 = c.p1;
    g.p2 = c.p2;
    g.height_m = c.height_above_floor_m;
    // Default mounting (camera x -> body -y, camera y -> body -x, looking
    // down), tilted by roll about body x, then pitch about body y, then
    // turned by mount_yaw about the body z axis: Rz Ry Rx base.
    const double d = M_PI / 180.0, a = c.mount_yaw_deg * d, p = c.mount_pitch_deg * d,
                 r = c.mount_roll_deg * d;
    const double base[9] = {0, -1, 0, -1, 0, 0, 0, 0, -1};
    const double rz[9] = {std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1};
    const double ry[9] = {std::cos(p), 0, std::sin(p), 0, 1, 0, -std::sin(p), 0, std::cos(p)};
    const double rx[9] = {1, 0, 0, 0, std::cos(r), -std::sin(r), 0, std::sin(r), std::cos(r)};
    double tilt[9], m[9];
    multiply3(rx, base, tilt);
    multiply3(ry, tilt, m);
    multiply3(rz, m, g.R_bc);
    g.t_bc[0] = c.offset_x_m;
    g.t_bc[1] = c.offset_y_m;
    g.t_bc[2] = 0.0;
    return g;
}

}  // namespace suelo
