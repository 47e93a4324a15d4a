#include "vo/fixed_pattern.h"

#include <algorithm>
#include <cmath>

#include "vo/kernels.h"

namespace suelo::vo {

int fixed_pattern_frames(double fps, double span_s) {
    const double n = fps * span_s;
    return n >= 16 ? static_cast<int>(std::min(n, 1048576.0)) : 16;
}

FixedPatternMap::FixedPatternMap(const FixedPatternParams& p, int w, int h)
    : p_(p),
      cols_(p.cell > 0 ? w / p.cell : 0),
      rows_(p.cell > 0 ? h / p.cell : 0),
      sums_(static_cast<size_t>(cols_) * rows_),
      average_(sums_.size()),
      flags_(sums_.size()),
      grown_(sums_.size()) {
    while ((2 << shift_) <= p.frames && shift_ < 20)
        ++shift_;
    frames_ = 1 << shift_;  // frames, to a power of two below
    const double early = std::ceil(std::clamp(p.early, 0.0, 1.0) * frames_);
    early_frames_ = std::max<int64_t>(1, static_cast<int64_t>(early));
}

uint64_t FixedPatternMap::update(const ImageView& l1, double moved_px) {
    const int rows4 = l1.height / 4;
    if (!p_.enabled || cols_ == 0 || rows_ == 0)
        return block_sum(l1.data, 4 * l1.stride, l1.width, rows4);
    // Per cell: the every-4th rows inside it; the rest of the picture (a
    // width or height that is not a multiple of the cell) adds to the light.
    uint64_t light = 0;
    const int c4 = p_.cell / 4;  // sampled rows per cell
    for (int r = 0; r < rows_; ++r)
        for (int c = 0; c < cols_; ++c) {
            const uint32_t s =
                block_sum(l1.row(4 * r * c4) + c * p_.cell, 4 * l1.stride, p_.cell, c4);
            sums_[static_cast<size_t>(r) * cols_ + c] = s;
            light += s;
        }
    if (cols_ * p_.cell < l1.width)
        light += block_sum(l1.data + cols_ * p_.cell, 4 * l1.stride, l1.width - cols_ * p_.cell,
                           rows_ * c4);
    if (rows_ * c4 < rows4)
        light += block_sum(l1.row(4 * rows_ * c4), 4 * l1.stride, l1.width, rows4 - rows_ * c4);
    if (moved_px < p_.min_px) return light;
    // The first `frames` frames of motion summed, then averaged once; from
    // there an exponential average over 2^shift_ frames (shifts, no
    // divisions: an int64 division is a library call on the A17).
    // The flags are refreshed every 32 frames of motion: a keyframe's
    // selection needs no fresher map.
    if (learned_ < frames_) {
        for (size_t i = 0; i < sums_.size(); ++i)
            average_[i] += static_cast<int64_t>(sums_[i]) << 16;
        if (++learned_ == frames_) {
            for (int64_t& a : average_)
                a /= frames_;
            reflag(1.0);
        } else if (learned_ >= early_frames_ && learned_ % 32 == 0) {
            // The floor's texture left in a shorter average is larger by
            // sqrt(span / frames seen): the threshold is raised as much.
            reflag(std::sqrt(static_cast<double>(frames_) / static_cast<double>(learned_)));
        }
        return light;
    }
    for (size_t i = 0; i < sums_.size(); ++i)
        average_[i] += ((static_cast<int64_t>(sums_[i]) << 16) - average_[i]) >> shift_;
    if (++learned_ % 32 == 0) reflag(1.0);
    return light;
}

void FixedPatternMap::reflag(double raise) {
    // A differential-drive robot moves the floor through the image along
    // the columns (driving) or round the centre (turning): a floor stripe
    // along the direction of travel never averages out, but it is the same
    // all down its column. What stands out from its column's own average
    // does not come from the floor: a reflection, a shadow's band, a smudge.
    // While learning, average_ holds sums, not averages: the threshold is
    // relative to their mean, so they compare as they are.
    int64_t total = 0;
    for (int64_t a : average_)
        total += a;
    const double mean = static_cast<double>(total) / static_cast<double>(average_.size());
    const double limit = p_.threshold * raise * mean;
    flagged_ = 0;
    for (int c = 0; c < cols_; ++c) {
        int64_t col = 0;
        for (int r = 0; r < rows_; ++r)
            col += average_[static_cast<size_t>(r) * cols_ + c];
        const double col_mean = static_cast<double>(col) / rows_;
        for (int r = 0; r < rows_; ++r) {
            const size_t i = static_cast<size_t>(r) * cols_ + c;
            flags_[i] = std::fabs(static_cast<double>(average_[i]) - col_mean) > limit;
            flagged_ += flags_[i];
        }
    }
    // So much standing out is the floor's own large-scale pattern not yet
    // averaged out, not an artefact: nothing is excluded.
    if (flagged_ > p_.max_flagged * static_cast<double>(average_.size())) {
        std::fill(flags_.begin(), flags_.end(), 0);
        flagged_ = 0;
    }
    for (int k = 0; k < p_.grow && flagged_ > 0; ++k)
        grow();
}

// Every cell with a flagged neighbour (8-connected) flagged too.
void FixedPatternMap::grow() {
    grown_ = flags_;
    flagged_ = 0;
    for (int r = 0; r < rows_; ++r)
        for (int c = 0; c < cols_; ++c) {
            uint8_t any = 0;
            for (int rr = std::max(0, r - 1); rr <= std::min(rows_ - 1, r + 1); ++rr)
                for (int cc = std::max(0, c - 1); cc <= std::min(cols_ - 1, c + 1); ++cc)
                    any |= grown_[static_cast<size_t>(rr) * cols_ + cc];
            flags_[static_cast<size_t>(r) * cols_ + c] = any;
            flagged_ += any;
        }
}

bool FixedPatternMap::excluded(int x0, int y0, int x1, int y1) const {
    if (!active() || flagged_ == 0) return false;
    const int side = 2 * p_.cell;  // full resolution
    const int c0 = std::max(0, x0 / side), c1 = std::min(cols_ - 1, (x1 - 1) / side);
    const int r0 = std::max(0, y0 / side), r1 = std::min(rows_ - 1, (y1 - 1) / side);
    for (int r = r0; r <= r1; ++r)
        for (int c = c0; c <= c1; ++c)
            if (flag(c, r)) return true;
    return false;
}

}  // namespace suelo::vo
