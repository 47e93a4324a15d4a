#include "tests/support/render.h"

#include <cmath>

namespace suelo::test {
void render_view(const FloorTexture& tex, const Pose2& pose, const vo::CameraGeometry& cam,
                 vo::Image& out, double brightness) {
    const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
    for (int v = 0; v < out.height(); ++v) {
        uint8_t* row = out.row(v);
        for (int u = 0; u < out.width(); ++u) {
            // Pixel -> body frame (x forward, y left) -> world.
            double bx = 0, by = 0;
            vo::pixel_to_floor(cam, u, v, bx, by);
            const double wx = pose.x + c * bx - s * by;
            const double wy = pose.y + s * bx + c * by;
            double g = tex.at(wx, wy) + brightness;
            g = g < 0 ? 0 : (g > 255 ? 255 : g);
            row[u] = static_cast<uint8_t>(std::lround(g));
        }
    }
}

}  // namespace suelo::test
