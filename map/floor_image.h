// A keyframe of the floor map as the floor itself looks: a square grid of
// cells on the floor plane, in the body frame (x forward, y left), each the
// mean grey level of the camera pixels that see it. The grid is about four
// camera pixels to a cell (0.5 mm at the robot's 55 mm), so a keyframe is
// 12 KB, and two of them taken at any two poses differ by a rigid SE(2)
// motion of the floor only: the lens, the mounting and the scale are taken
// out once, here (a lookup table built at start-up from the camera model).
// Pure computation; sample() allocates nothing.
#pragma once

#include <cstdint>
#include <vector>

#include "base/camera_model.h"
#include "vo/fixed_pattern.h"
#include "vo/image.h"

namespace suelo::map {

// A cell left out of the floor sample: an image-fixed pattern lies over it
// (vo/fixed_pattern.h: an LED reflection, the chassis shadow), which would
// sit in both images of every closure and pull the match towards the
// camera's own pose. The floor's grey levels are stored from 1 up.
constexpr uint8_t kMaskedCell = 0;

// The grid: cells x cells, `resolution_m` apart, centred on the floor point
// under the image centre. Cell (c, r) holds the floor point
//   X = centre_x + (size / 2 - r - 0.5) res   (row 0 forward)
//   Y = centre_y + (size / 2 - c - 0.5) res   (column 0 left)
struct FloorGrid {
    int cells = 0;
    double resolution_m = 0;
    double centre_x = 0, centre_y = 0;
    // Body-frame floor point of a (fractional) cell position, and back.
    void to_floor(double c, double r, double& X, double& Y) const;
    void to_cell(double X, double Y, double& c, double& r) const;
};

struct FloorImage {
    std::vector<uint8_t> pixels;  // cells * cells, row-major
};

class FloorSampler {
  public:
    // Start-up: the grid for this camera and image size (cells of `pixels`
    // camera pixels, at most max_cells a side, inside the image).
    FloorSampler() = default;  // ok() false
    FloorSampler(const CameraGeometry& cam, int width, int height, int pixels = 4,
                 int max_cells = 128);
    const FloorGrid& grid() const { return grid_; }
    bool ok() const { return grid_.cells > 0; }
    // The floor under one frame; out.pixels must hold cells * cells. The
    // cells whose box touches a cell `fixed` flags are kMaskedCell.
    void sample(const vo::ImageView& grey, FloorImage& out,
                const vo::FixedPatternMap* fixed = nullptr) const {
        sample(grey, out.pixels.data(), fixed);
    }
    void sample(const vo::ImageView& grey, uint8_t* out,
                const vo::FixedPatternMap* fixed = nullptr) const;
    // The plain loops sample() must agree with bit for bit (tests).
    void sample_reference(const vo::ImageView& grey, uint8_t* out,
                          const vo::FixedPatternMap* fixed = nullptr) const;
    FloorImage make_image() const;  // start-up: a buffer of the right size

  private:
    void mask(const vo::FixedPatternMap* fixed, uint8_t* out) const;
    void mask_slow(const vo::FixedPatternMap& fixed, uint8_t* out) const;
    void index_pattern(int width, int height);
    FloorGrid grid_;
    int box_ = 4;                      // box of box x box pixels averaged per cell
    std::vector<uint16_t> row_, col_;  // per cell: the top-left pixel of its box
    // Per cell: the fixed-pattern cell its box's top-left pixel lies in and
    // whether the box reaches into the next column / row of them, for the
    // pattern map's default geometry (pattern_ pixels a side, cols x rows).
    struct PatternCell {
        uint8_t c = 0, r = 0, right = 0, down = 0;
    };
    std::vector<PatternCell> pattern_;
    int pattern_px_ = 0, pattern_cols_ = 0, pattern_rows_ = 0;
};

}  // namespace suelo::map
