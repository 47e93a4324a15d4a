#include "map/floor_image.h"

#include <algorithm>
#include <cmath>

namespace suelo::map {

void FloorGrid::to_floor(double c, double r, double& X, double& Y) const {
    X = centre_x + (cells / 2.0 - r - 0.5) * resolution_m;
    Y = centre_y + (cells / 2.0 - c - 0.5) * resolution_m;
}

void FloorGrid::to_cell(double X, double Y, double& c, double& r) const {
    r = cells / 2.0 - 0.5 - (X - centre_x) / resolution_m;
    c = cells / 2.0 - 0.5 - (Y - centre_y) / resolution_m;
}

namespace {

// The largest grid whose every cell's box lies inside the image.
bool fits(const CameraGeometry& cam, const FloorGrid& g, int box, int width, int height,
          std::vector<int32_t>* offsets) {
    for (int r = 0; r < g.cells; ++r)
        for (int c = 0; c < g.cells; ++c) {
            double X, Y, u, v;
            g.to_floor(c, r, X, Y);
            if (!floor_to_pixel(cam, X, Y, u, v)) return false;
            const int x0 = static_cast<int>(std::lround(u - box / 2.0));
            const int y0 = static_cast<int>(std::lround(v - box / 2.0));
            if (x0 < 0 || y0 < 0 || x0 + box > width || y0 + box > height) return false;
            if (offsets) offsets->push_back(y0 * width + x0);
        }
    return true;
}

}  // namespace

FloorSampler::FloorSampler(const CameraGeometry& cam, int width, int height, int pixels,
                           int max_cells)
    : box_(pixels), width_(width), height_(height) {
    FloorGrid g;
    g.resolution_m = pixels * cam.metres_per_pixel();
    if (!pixel_to_floor(cam, cam.cx, cam.cy, g.centre_x, g.centre_y)) return;
    for (g.cells = std::min(max_cells, std::min(width, height) / pixels); g.cells >= 8;
         g.cells -= 2)
        if (fits(cam, g, box_, width, height, nullptr)) break;
    if (g.cells < 8) return;
    offset_.reserve(static_cast<size_t>(g.cells) * g.cells);
    fits(cam, g, box_, width, height, &offset_);
    grid_ = g;
}

FloorImage FloorSampler::make_image() const {
    FloorImage f;
    f.pixels.assign(static_cast<size_t>(grid_.cells) * grid_.cells, 0);
    return f;
}

void FloorSampler::sample(const vo::ImageView& grey, uint8_t* out) const {
    const int n = box_ * box_;
    for (size_t i = 0; i < offset_.size(); ++i) {
        const int y0 = offset_[i] / width_, x0 = offset_[i] % width_;
        int sum = 0;
        for (int y = 0; y < box_; ++y) {
            const uint8_t* row = grey.row(y0 + y) + x0;
            for (int x = 0; x < box_; ++x)
                sum += row[x];
        }
        out[i] = static_cast<uint8_t>((sum + n / 2) / n);
    }
}

}  // namespace suelo::map
