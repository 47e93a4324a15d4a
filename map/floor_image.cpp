#include "map/floor_image.h"

#include <algorithm>
#include <cmath>
#include <cstring>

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
    index_pattern(width, height);
}

// The pattern cells of every box, for a pattern map of its default cells
// on this image (vo/fixed_pattern.h: cells of the half-resolution image).
void FloorSampler::index_pattern(int width, int height) {
    pattern_px_ = 2 * vo::FixedPatternParams{}.cell;
    pattern_cols_ = width / pattern_px_, pattern_rows_ = height / pattern_px_;
    if (pattern_cols_ < 1 || pattern_rows_ < 1 || pattern_cols_ > 255 || pattern_rows_ > 255 ||
        pattern_px_ < box_)
        return;
    pattern_.resize(row_.size());
    const int cmax = pattern_cols_ - 1, rmax = pattern_rows_ - 1;
    for (size_t i = 0; i < row_.size(); ++i) {
        const int c0 = std::min(cmax, col_[i] / pattern_px_),
                  r0 = std::min(rmax, row_[i] / pattern_px_);
        const int c1 = std::min(cmax, (col_[i] + box_ - 1) / pattern_px_);
        const int r1 = std::min(rmax, (row_[i] + box_ - 1) / pattern_px_);
        pattern_[i] = PatternCell{static_cast<uint8_t>(c0), static_cast<uint8_t>(r0),
                                  static_cast<uint8_t>(c1 - c0), static_cast<uint8_t>(r1 - r0)};
    }
}

FloorImage FloorSampler::make_image() const {
    FloorImage f;
    f.pixels.assign(static_cast<size_t>(grid_.cells) * grid_.cells, 0);
    return f;
}

namespace {

// The sum of a 4 x 4 box: a 32-bit load per row, its bytes added in two
// 16-bit lanes (even and odd bytes; at most 4 x 2 x 255 each), the lanes
// added at the end. Exact: the same sum as the plain loops, in a quarter
// of the loads.
inline int box_sum4(const uint8_t* p, int stride) {
    uint32_t even = 0, odd = 0;
    for (int y = 0; y < 4; ++y, p += stride) {
        uint32_t v;
        std::memcpy(&v, p, 4);
        even += v & 0x00ff00ffu;
        odd += (v >> 8) & 0x00ff00ffu;
    }
    const uint32_t s = even + odd;
    return static_cast<int>((s & 0xffffu) + (s >> 16));
}

// The floor's grey levels start at 1: 0 is kMaskedCell.
inline uint8_t floor_level(int v) {
    return static_cast<uint8_t>(v < 1 ? 1 : v);
}

}  // namespace

void FloorSampler::sample(const vo::ImageView& grey, uint8_t* out,
                          const vo::FixedPatternMap* fixed) const {
    if (box_ != 4) {
        sample_reference(grey, out, fixed);
        return;
    }
    for (size_t i = 0; i < row_.size(); ++i)
        out[i] = floor_level((box_sum4(grey.row(row_[i]) + col_[i], grey.stride) + 8) >> 4);
    mask(fixed, out);
}

// Cells over a flagged fixed-pattern cell out (nothing before the pattern
// map is active or while it flags nothing).
void FloorSampler::mask(const vo::FixedPatternMap* fixed, uint8_t* out) const {
    if (!fixed || !fixed->active() || fixed->flagged() == 0 || fixed->cell_px() < box_) return;
    if (pattern_.empty() || fixed->cell_px() != pattern_px_ || fixed->cols() != pattern_cols_ ||
        fixed->rows() != pattern_rows_) {
        mask_slow(*fixed, out);
        return;
    }
    for (size_t i = 0; i < pattern_.size(); ++i) {
        const PatternCell& p = pattern_[i];
        if (fixed->flag(p.c, p.r) || (p.right && fixed->flag(p.c + 1, p.r)) ||
            (p.down && (fixed->flag(p.c, p.r + 1) || (p.right && fixed->flag(p.c + 1, p.r + 1)))))
            out[i] = kMaskedCell;
    }
}

// A box is smaller than a pattern cell: it touches at most 2 x 2 of them
// (the same cells FixedPatternMap::excluded() would look at).
void FloorSampler::mask_slow(const vo::FixedPatternMap& fixed, uint8_t* out) const {
    const int side = fixed.cell_px(), cmax = fixed.cols() - 1, rmax = fixed.rows() - 1;
    for (size_t i = 0; i < row_.size(); ++i) {
        const int c0 = std::min(cmax, col_[i] / side), r0 = std::min(rmax, row_[i] / side);
        const int c1 = std::min(cmax, (col_[i] + box_ - 1) / side);
        const int r1 = std::min(rmax, (row_[i] + box_ - 1) / side);
        if (fixed.flag(c0, r0) || fixed.flag(c1, r0) || fixed.flag(c0, r1) || fixed.flag(c1, r1))
            out[i] = kMaskedCell;
    }
}

void FloorSampler::sample_reference(const vo::ImageView& grey, uint8_t* out,
                                    const vo::FixedPatternMap* fixed) const {
    const int n = box_ * box_;
    for (size_t i = 0; i < row_.size(); ++i) {
        const uint8_t* p = grey.row(row_[i]) + col_[i];
        int sum = 0;
        for (int y = 0; y < box_; ++y, p += grey.stride)
            for (int x = 0; x < box_; ++x)
                sum += p[x];
        out[i] = floor_level((sum + n / 2) / n);
    }
    mask(fixed, out);
}

}  // namespace suelo::map
