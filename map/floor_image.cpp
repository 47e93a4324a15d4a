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
    : box_(pixels) {
    FloorGrid g;
    g.resolution_m = pixels * cam.metres_per_pixel();
    if (!pixel_to_floor(cam, cam.cx, cam.cy, g.centre_x, g.centre_y)) return;
    for (g.cells = std::min(max_cells, std::min(width, height) / pixels); g.cells >= 8;
         g.cells -= 2)
        if (fits(cam, g, box_, width, height, nullptr)) break;
    if (g.cells < 8) return;
    std::vector<int32_t> offsets;
    offsets.reserve(static_cast<size_t>(g.cells) * g.cells);
    fits(cam, g, box_, width, height, &offsets);
    for (const int32_t o : offsets) {  // inside the image: both fit 16 bits
        row_.push_back(static_cast<uint16_t>(o / width));
        col_.push_back(static_cast<uint16_t>(o % width));
    }
    grid_ = g;
}

FloorImage FloorSampler::make_image() const {
    FloorImage f;
    f.pixels.assign(static_cast<size_t>(grid_.cells) * grid_.cells, 0);
    return f;
}

namespace {

// The mean of each cell's box x box pixels, rounded; `Box` > 0 fixes it at
// compile time (the loops unrolled, the division a shift for 4).
template <int Box>
void box_means(const vo::ImageView& grey, const std::vector<uint16_t>& row,
               const std::vector<uint16_t>& col, int box, uint8_t* out) {
    const int b = Box > 0 ? Box : box, n = b * b;
    for (size_t i = 0; i < row.size(); ++i) {
        const uint8_t* p = grey.row(row[i]) + col[i];
        int sum = 0;
        for (int y = 0; y < b; ++y, p += grey.stride)
            for (int x = 0; x < b; ++x)
                sum += p[x];
        out[i] = static_cast<uint8_t>((sum + n / 2) / n);
    }
}

}  // namespace

void FloorSampler::sample(const vo::ImageView& grey, uint8_t* out) const {
    if (box_ == 4)
        box_means<4>(grey, row_, col_, box_, out);
    else
        box_means<0>(grey, row_, col_, box_, out);
}

}  // namespace suelo::map
