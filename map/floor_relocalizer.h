// Where on a floor map the robot is when it does not know (a saved map, an
// unknown start: teach and repeat): a search over every keyframe at any
// yaw, coarse enough to be cheap, for the floor under the robot now.
//  - Each keyframe is kept a second time at a quarter of its resolution
//    (boxes of 4 x 4 cells, 2 mm at 0.5 mm cells), with its spread at each
//    shift of the search.
//  - The current floor gives one template per yaw (every yaw_step_deg
//    around the circle): the disc of radius disc_cells coarse cells about
//    the grid centre, rotated, zero mean and unit norm.
//  - Each template is slid over each keyframe by +-shift_cells coarse cells
//    about the keyframe's centre: keyframes lie a few millimetres apart
//    along the path driven, so one of them is that near the robot.
//  - The ZNCC peaks, one per keyframe, best first, become hypotheses
//    T_kc (the current body frame in the keyframe's), to be verified by
//    the fine matcher (map/floor_match.h) and by a second keyframe
//    (map/floor_map.h): the coarse peak is a prediction, never a verdict.
// 1.9 M multiply-adds per keyframe at the defaults (120 yaws x 49 shifts x
// 317 samples), in contiguous rows. The floor map runs it over the few
// keyframes its index shortlists (prepare(), peak()), not over every one.
// Pure computation: search() and peak() allocate nothing once the
// keyframes are in (add() allocates, at load).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "base/se2.h"
#include "map/floor_image.h"

namespace suelo::map {

struct RelocalizeParams {
    double yaw_step_deg = 3.0;  // templates around the full circle
    int disc_cells = 10;        // the template's radius, coarse cells (less on a small grid)
    int shift_cells = 3;        // +- coarse cells about each keyframe's centre
    double min_score = 0.5;     // coarse ZNCC below this is no hypothesis
    // Peaks within this of a better one (in the map) are the same place.
    double same_place_m = 0.003, same_place_deg = 6.0;
};

struct RelocalizeHypothesis {
    size_t keyframe = 0;   // as added
    Se2 key_from_current;  // T_kc
    double score = -1;     // coarse ZNCC
};

class FloorRelocalizer {
  public:
    FloorRelocalizer(const FloorGrid& grid, const RelocalizeParams& p);
    // The grid holds a disc of 5+ cells at every shift (else search() finds nothing).
    bool usable() const { return usable_; }
    // What usable() needs: a grid of at least this many cells a side.
    static int min_cells(const RelocalizeParams& p);
    // A keyframe, indexed in the order added (allocates).
    void add(const FloorImage& key);
    size_t size() const { return keys_; }
    // Up to `max` hypotheses for the floor `cur`, best first: the best peak
    // of each keyframe whose `skip` is false (null: none skipped) scoring
    // at least min_score, a peak dropped when a better one puts the robot
    // at the same place (key_pose[k] * T_kc; key_pose: the keyframes' map
    // poses). Returns how many were written.
    size_t search(const FloorImage& cur, const Se2* key_pose, const uint8_t* skip,
                  RelocalizeHypothesis* out, size_t max);
    // The search over chosen keyframes (the index's candidates,
    // map/floor_index.h), none added: the current floor first, then each
    // keyframe's best peak, kept in the list like search()'s (keep()).
    void prepare(const FloorImage& cur) { build_templates(cur); }
    // False when keyframe `key` (numbered k) has no peak of min_score.
    bool peak(const FloorImage& key, size_t k, RelocalizeHypothesis& out);
    size_t keep(const RelocalizeHypothesis& h, const Se2* key_pose, RelocalizeHypothesis* out,
                size_t found, size_t max) const {
        return insert(h, key_pose, out, found, max);
    }
    // Two map poses within same_place_m and same_place_deg.
    bool same_place(const Se2& a, const Se2& b) const;
    size_t yaws() const { return yaws_; }
    size_t samples() const { return samples_; }

  private:
    struct Run {
        int row, col0, len;  // a disc row: coarse row and first column offsets, length
    };
    struct Peak {
        double score = -2;
        int yaw = 0, dc = 0, dr = 0;
    };
    void coarse(const FloorImage& img, float* out) const;
    void build_templates(const FloorImage& cur);
    void shift_norms(const float* key, float* out) const;
    Peak best_peak(const float* key, const float* inv_norm) const;
    Se2 key_from_current(const Peak& p) const;
    void coarse_to_floor(double cc, double cr, double& X, double& Y) const;
    size_t insert(const RelocalizeHypothesis& h, const Se2* key_pose, RelocalizeHypothesis* out,
                  size_t found, size_t max) const;

    FloorGrid grid_;
    RelocalizeParams p_;
    bool usable_ = false;
    int half_ = 0, side_ = 0;  // coarse cells: -half..half a side
    size_t yaws_ = 0, samples_ = 0, keys_ = 0;
    std::vector<Run> runs_;            // the disc, row by row
    std::vector<float> key_images_;    // side^2 per keyframe
    std::vector<float> key_inv_norm_;  // per keyframe per shift: 1 / |key - mean| over the disc
    std::vector<float> templates_;     // yaws x samples, zero mean, unit norm
    std::vector<float> cur_coarse_;    // side^2
    std::vector<float> one_key_, one_inv_norm_;  // peak()'s keyframe
};

}  // namespace suelo::map
