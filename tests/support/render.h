// Renders what the downward camera sees of a procedural floor, for tests
// that need frames with a known motion between them.
#pragma once

#include <cstdint>

#include "hal/sim/floor_texture.h"
#include "vo/image.h"
#include "vo/motion_estimator.h"

namespace suelo::test {

using sim::FloorTexture;

// Robot pose on the floor: position (m) and heading (rad).
struct Pose2 {
    double x = 0, y = 0, yaw = 0;
};

// Renders the view from `pose` (camera on the rotation axis, image up =
// forward, image right = right) with an optional brightness offset.
void render_view(const FloorTexture& tex, const Pose2& pose, const vo::CameraGeometry& cam,
                 vo::Image& out, double brightness = 0.0);

}  // namespace suelo::test
