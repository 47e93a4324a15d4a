#include "hal/sim/floor_view.h"

#include <cmath>

namespace suelo::sim {
void render_view(const FloorTexture& tex, const Pose2& pose, const CameraGeometry& cam,
                 uint8_t* out, int width, int height, size_t stride, double brightness) {
    const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
    for (int v = 0; v < height; ++v) {
        uint8_t* row = out + static_cast<size_t>(v) * stride;
        for (int u = 0; u < width; ++u) {
            // Pixel -> body frame (x forward, y left) -> world.
            double bx = 0, by = 0;
            pixel_to_floor(cam, u, v, bx, by);
            const double wx = pose.x + c * bx - s * by;
            const double wy = pose.y + s * bx + c * by;
            double g = tex.at(wx, wy) + brightness;
            g = g < 0 ? 0 : (g > 255 ? 255 : g);
            row[u] = static_cast<uint8_t>(std::lround(g));
        }
    }
}

}  // namespace suelo::sim
