#include "firmware/config/camera_config.h"

#include <cmath>

namespace suelo {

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
    // down), then turned by mount_yaw about the body z axis.
    const double a = c.mount_yaw_deg * M_PI / 180.0, ca = std::cos(a), sa = std::sin(a);
    const double base[9] = {0, -1, 0, -1, 0, 0, 0, 0, -1};
    const double rz[9] = {ca, -sa, 0, sa, ca, 0, 0, 0, 1};
    for (int r = 0; r < 3; ++r)
        for (int k = 0; k < 3; ++k) {
            double v = 0;
            for (int j = 0; j < 3; ++j)
                v += rz[r * 3 + j] * base[j * 3 + k];
            g.R_bc[r * 3 + k] = v;
        }
    g.t_bc[0] = c.offset_x_m;
    g.t_bc[1] = c.offset_y_m;
    g.t_bc[2] = 0.0;
    return g;
}

}  // namespace suelo
