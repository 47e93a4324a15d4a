// What stays put in the image while the floor moves: a specular LED
// reflection, the chassis shadow, a smudge on the lens. Averaged over many
// frames of a moving floor, the texture blurs to its mean grey and what is
// left is what belongs to the image, not to the floor. The map keeps that
// long-term average per cell of the half-resolution image (from every 4th
// row, as the light measure does) and flags the cells that stand out from
// their column's average (a floor stripe along the travel is the same all
// down its column; see reflag()); the selector puts no patch on them, since
// an image-fixed pattern pulls a patch's alignment towards zero motion.
// Allocated at construction; update() allocates nothing.
#pragma once

#include <cstdint>
#include <vector>

#include "vo/image.h"

namespace suelo::vo {

struct FixedPatternParams {
    bool enabled = true;
    int cell = 16;  // half-resolution pixels per cell side
    // Frames of motion the average spans (a power of 2 at or below): a
    // time at the camera's rate, fixed_pattern_frames(fps).
    int frames = 1024;
    double min_px = 0.25;       // a frame moved at least this much (full-res px) counts
    double threshold = 0.12;    // a cell this far from the average (fraction) is flagged...
    double max_flagged = 0.35;  // ...unless more than this share would be: then none
    // Cells next to a flagged one are flagged too, `grow` deep: a pattern
    // pulls an alignment through its gradient, and a reflection's flanks
    // reach past where its level stands out.
    int grow = 1;
    // Flags from this share of the span on (until then none), the threshold
    // raised by sqrt(span / frames seen): the floor's texture left in a
    // shorter average is larger by that much, and a lamp's reflection stands
    // out long before the span is full.
    double early = 0.125;
};

// The average's span, seconds of motion: 1024 frames at 90 fps.
constexpr double kFixedPatternSpanS = 11.4;
// FixedPatternParams::frames for a camera at `fps` frames a second: the
// span's frames (at least 16).
int fixed_pattern_frames(double fps, double span_s = kFixedPatternSpanS);

class FixedPatternMap {
  public:
    // level1_width x level1_height: the half-resolution image.
    FixedPatternMap(const FixedPatternParams& p, int level1_width, int level1_height);

    // The sum of every 4th row of the half-resolution image `l1` (the frame's
    // light, see VisualOdometry), computed per cell on the way; `moved`: the
    // image moved this many full-res pixels since the previous frame (the
    // average learns only from a moving floor).
    uint64_t update(const ImageView& l1, double moved_px);

    // Whether the average spans its whole span of motion.
    bool ready() const { return learned_ >= frames_; }
    // Whether the flags are in use: from the early share of the span on.
    bool active() const { return learned_ >= early_frames_; }
    // Whether the full-resolution rectangle [x0, x1) x [y0, y1) touches a
    // flagged cell (false until active()).
    bool excluded(int x0, int y0, int x1, int y1) const;
    int flagged() const { return flagged_; }     // cells flagged now
    int cell_px() const { return 2 * p_.cell; }  // a cell's side, full-resolution pixels
    int cols() const { return cols_; }
    int rows() const { return rows_; }
    bool flag(int c, int r) const { return flags_[static_cast<size_t>(r) * cols_ + c] != 0; }

  private:
    // Flags from the average, the threshold raised by `raise` (1 once the
    // average spans its whole span).
    void reflag(double raise);
    void grow();

    FixedPatternParams p_;
    int cols_, rows_;
    std::vector<uint32_t> sums_;          // this frame, per cell
    std::vector<int64_t> average_;        // per cell, Q16 grey-level sums
    std::vector<uint8_t> flags_, grown_;  // grown_: grow()'s scratch
    int shift_ = 0, frames_ = 1;          // frames_ = 2^shift_ <= p.frames
    int64_t early_frames_ = 1;            // active() from here
    int64_t learned_ = 0;                 // frames of motion seen
    int flagged_ = 0;
};

}  // namespace suelo::vo
