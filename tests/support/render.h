// Frames of the procedural floor with a known motion between them, for the
// tests: hal/sim's floor view into a vo::Image.
#pragma once

#include "hal/sim/floor_view.h"
#include "vo/image.h"

namespace suelo::test {

using sim::FloorTexture;
using sim::Pose2;

inline void render_view(const FloorTexture& tex, const Pose2& pose, const CameraGeometry& cam,
                        vo::Image& out, double brightness = 0.0) {
    sim::render_view(tex, pose, cam, out.data(), out.width(), out.height(),
                     static_cast<size_t>(out.width()), brightness);
}

}  // namespace suelo::test
