// Renders what the downward camera sees of the floor from a pose: frames with
// a known motion between them, for the tests and the benchmarks.
#pragma once

#include <cstddef>
#include <cstdint>

#include "base/camera_model.h"
#include "hal/sim/floor_texture.h"

namespace suelo::sim {

// Robot pose on the floor: position (m) and heading (rad).
struct Pose2 {
    double x = 0, y = 0, yaw = 0;
};

// Renders the view from `pose` (camera on the rotation axis, image up =
// forward, image right = right) with an optional brightness offset.
// `out` holds height rows of width grey pixels, `stride` bytes apart.
void render_view(const FloorTexture& tex, const Pose2& pose, const CameraGeometry& cam,
                 uint8_t* out, int width, int height, size_t stride, double brightness = 0.0);

}  // namespace suelo::sim
