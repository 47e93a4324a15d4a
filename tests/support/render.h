// Renders what the downward camera sees of a procedural floor, for tests
// that need frames with a known motion between them.
#pragma once

#include <cstdint>

#include "vo/image.h"
#include "vo/motion_estimator.h"

namespace suelo::test {

// Smooth value noise in three octaves on a hashed lattice: deterministic,
// textured at every scale the tracker looks at, never periodic.
class FloorTexture {
  public:
    explicit FloorTexture(uint32_t seed = 1, double cell_m = 0.0004) : seed_(seed), cell_(cell_m) {}
    // Grey level 0..255 at floor point (X, Y), metres.
    double at(double X, double Y) const;

  private:
    double octave(double x, double y, uint32_t salt) const;
    uint32_t seed_;
    double cell_;
};

// Robot pose on the floor: position (m) and heading (rad).
struct Pose2 {
    double x = 0, y = 0, yaw = 0;
};

// Renders the view from `pose` (camera on the rotation axis, image up =
// forward, image right = right) with an optional brightness offset.
void render_view(const FloorTexture& tex, const Pose2& pose, const vo::CameraGeometry& cam,
                 vo::Image& out, double brightness = 0.0);

}  // namespace suelo::test
