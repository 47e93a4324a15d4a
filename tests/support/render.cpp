#include "tests/support/render.h"

#include <cmath>

namespace suelo::test {
namespace {

uint32_t hash(int32_t x, int32_t y, uint32_t s) {
    uint32_t h = static_cast<uint32_t>(x) * 0x8da6b343u ^ static_cast<uint32_t>(y) * 0xd8163841u ^
                 s * 0xcb1ab31fu;
    h ^= h >> 13;
    h *= 0x5bd1e995u;
    h ^= h >> 15;
    return h;
}

double smooth(double t) {
    return t * t * (3.0 - 2.0 * t);
}

}  // namespace

double FloorTexture::octave(double x, double y, uint32_t salt) const {
    const double fx = std::floor(x), fy = std::floor(y);
    const int32_t ix = static_cast<int32_t>(fx), iy = static_cast<int32_t>(fy);
    const double tx = smooth(x - fx), ty = smooth(y - fy);
    auto v = [&](int32_t a, int32_t b) { return (hash(a, b, seed_ + salt) & 0xffff) / 65535.0; };
    const double a = v(ix, iy) + (v(ix + 1, iy) - v(ix, iy)) * tx;
    const double b = v(ix, iy + 1) + (v(ix + 1, iy + 1) - v(ix, iy + 1)) * tx;
    return a + (b - a) * ty;
}

double FloorTexture::at(double X, double Y) const {
    const double x = X / cell_, y = Y / cell_;
    const double n = 0.5 * octave(x, y, 0) + 0.3 * octave(x / 2.3, y / 2.3, 7) +
                     0.2 * octave(x / 5.9, y / 5.9, 13);
    return 255.0 * n;
}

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
