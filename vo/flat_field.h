// Vignetting correction. Every lens darkens towards the image corners; at
// least by the natural cos^4 law of the ray angle (exponent 2 of 1 + r^2,
// r the normalized undistorted radius), more with mechanical vignetting.
// The darkening is fixed in the image while the floor moves under it, so on
// low-contrast floors it pulls every patch alignment towards zero shift and
// the odometry under-reads distance. The correction multiplies each pixel by
// (1 + r^2)^exponent, precomputed in Q8 at start-up (capped at 4x).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "base/camera_model.h"

namespace suelo::vo {

class FlatField {
  public:
    // exponent 0 disables the correction.
    FlatField(const CameraGeometry& cam, int width, int height, double exponent);
    bool enabled() const { return !gain_.empty(); }
    // In place on a width x height image with stride == width.
    void apply(uint8_t* pixels) const;
    uint16_t gain_at(int x, int y) const { return gain_[static_cast<size_t>(y) * width_ + x]; }

  private:
    int width_, height_;
    std::vector<uint16_t> gain_;
};

}  // namespace suelo::vo
