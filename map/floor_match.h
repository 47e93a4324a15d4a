// Aligns the floor under the robot now with a keyframe of the floor map
// (map/floor_image.h): the rigid motion T_kc taking the current body frame
// to the keyframe's, from a prediction that may be millimetres and a few
// degrees off (the odometry's drift since the keyframe was taken).
//  1. coarse: zero-mean normalized cross-correlation (ZNCC) of every
//     third cell, nearest-cell sampling, over integer cell shifts of
//     +-search_cells around the prediction, at yaw offsets of +-yaw_span;
//  2. fine: Gauss-Newton on (yaw, x, y) over every other cell of the
//     overlap, bilinear, on intensities normalized to zero mean and unit
//     variance (the light may differ from the first pass), from the peak
//     and from the best other peak 3+ cells away;
//  3. the refined ZNCC must reach min_zncc, and its error 1 - zncc be at
//     most 1 / min_distinctness of the other peak's.
// A floor that repeats (tiles, a woven carpet) gives several peaks and fails
// the distinctness test: a closure is refused rather than made on the wrong
// period.
// Pure computation, no allocation.
#pragma once

#include <vector>

#include "base/se2.h"
#include "map/floor_image.h"

namespace suelo::map {

struct MatchParams {
    int search_cells = 16;      // coarse search, +- cells (8 mm at 0.5 mm cells)
    double yaw_span_deg = 3.0;  // coarse yaw offsets, +-
    double yaw_step_deg = 1.5;
    double min_distinctness = 2.0;      // (1 - second peak) / (1 - peak), coarse
    double max_self_similarity = 0.92;  // a keyframe above this repeats: never matched
    double min_zncc = 0.75;             // after refinement
    int iterations = 12;
    double min_overlap = 0.5;  // of the current image's cells inside the keyframe
};

enum class MatchStatus : uint8_t { kOk, kNoOverlap, kAmbiguous, kLowScore, kNoConvergence };
const char* match_status_name(MatchStatus s);

struct MatchResult {
    MatchStatus status = MatchStatus::kNoOverlap;
    Se2 key_from_current;  // T_kc: a current body point p maps to R p + t in the keyframe's
    double coarse_zncc = 0, distinctness = 0, zncc = 0;
    // How far the found pose and the other peak's lie from the prediction:
    // an ambiguous floor is still matched when the prediction rules the
    // other peak out (FloorMap).
    double offset_m = 0, second_offset_m = 1e9;
    int iterations = 0;
    bool ok() const { return status == MatchStatus::kOk; }
};

class FloorMatcher {
  public:
    // Start-up: scratch for the coarse scores.
    FloorMatcher(const FloorGrid& grid, const MatchParams& p);
    // search_cells: this call's coarse radius (at most the constructed one;
    // 0: the constructed one).
    MatchResult match(const FloorImage& key, const FloorImage& cur, const Se2& predicted,
                      int search_cells = 0);
    const FloorGrid& grid() const { return grid_; }
    // The highest other peak of an image's correlation with itself shifted
    // (3+ cells, within the search): near 1 for a floor that repeats within
    // the search (tiles, a woven carpet), where no match can tell the
    // periods apart.
    double self_similarity(const FloorImage& img);

  private:
    struct Peak {
        double score = -2;
        int yaw = 0, dr = 0, dc = 0;  // yaw index, cell shift
    };
    Peak second_peak(int yaws, int radius, const Peak& best) const;
    void coarse_yaw(const FloorImage& key, const FloorImage& cur, const Se2& t, int radius,
                    double* score);
    double polish(const FloorImage& key, const FloorImage& cur, Se2& t, int& iterations);
    double refined_second(const FloorImage& key, const FloorImage& cur, Se2& t, const Se2& first,
                          double coarse);
    FloorGrid grid_;
    MatchParams p_;
    int radius_ = 0, yaws_ = 0;
    std::vector<double> scores_;  // yaws x (2 radius + 1)^2
    std::vector<int> samples_;    // coarse samples: key column, key row, current value
};

// ZNCC of cur against key at T_kc (bilinear), over their overlap; the
// fraction of cur's cells inside key in *overlap. For checks and tests.
double zncc_at(const FloorGrid& grid, const FloorImage& key, const FloorImage& cur, const Se2& t,
               double* overlap = nullptr);

}  // namespace suelo::map
