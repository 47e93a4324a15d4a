// Frames of the procedural floor with a known motion between them, for the
// tests: hal/sim's floor view into a vo::Image.
#pragma once

#include "hal/sim/floor_view.h"
#include "vo/image.h"

namespace suelo::test {

using sim::FloorTexture;
using sim::Pose2;

// A distortion-free camera looking straight down, principal point centred.
inline CameraGeometry pinhole(int width, int height, double f, double height_m) {
    CameraGeometry c;
    c.fx = c.fy = f;
    c.cx = (width - 1) / 2.0;
    c.cy = (height - 1) / 2.0;
    c.height_m = height_m;
    return c;
}

inline void render_view(const FloorTexture& tex, const Pose2& pose, const CameraGeometry& cam,
                        vo::Image& out, double brightness = 0.0) {
    sim::render_view(tex, pose, cam, out.data(), out.width(), out.height(),
                     static_cast<size_t>(out.width()), brightness);
}

}  // namespace suelo::test
