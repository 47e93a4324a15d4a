#include "vo/flat_field.h"

#include <cmath>

#include "vo/kernels.h"

namespace suelo::vo {

FlatField::FlatField(const CameraGeometry& cam, int width, int height, double exponent)
    : width_(width), height_(height) {
    if (exponent == 0.0) return;
    gain_.resize(static_cast<size_t>(width) * height);
    for (int y = 0; y < height; ++y) {
        for (int x = 0; x < width; ++x) {
            double u = x, v = y;
            if (cam.distorted()) undistort_pixel(cam, x, y, u, v);
            const double xn = (u - cam.cx) / cam.fx, yn = (v - cam.cy) / cam.fy;
            double g = std::pow(1.0 + xn * xn + yn * yn, exponent);
            if (g > 4.0) g = 4.0;
            gain_[static_cast<size_t>(y) * width + x] =
                static_cast<uint16_t>(std::lround(256.0 * g));
        }
    }
}

void FlatField::apply(uint8_t* pixels) const {
    if (!gain_.empty()) apply_gain(pixels, gain_.data(), width_ * height_);
}

}  // namespace suelo::vo
