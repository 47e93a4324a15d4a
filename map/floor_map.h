// The floor map: keyframes of the floor (map/floor_image.h) at their poses,
// an SE(2) pose graph over them and the frames fed since (map/pose_graph.h),
// and loop closure. Fed one frame at a time with its odometry pose (every few
// millimetres of travel: FloorMapParams::node_spacing_m), it
//  - adds a node, linked to the previous one by the odometry between them;
//  - looks for keyframes near the node's map pose taken more than recent_s
//    earlier (an earlier pass over the same floor), aligns the frame with
//    the nearest two (map/floor_match.h) and, when both agree on where the
//    robot is, adds the two closures and optimizes the graph;
//  - keeps the frame as a new keyframe when no keyframe covers its place,
//    while the memory budget (max_keyframes) allows: floor already mapped
//    adds nothing, so memory grows with the floor covered, not the time.
// The map-corrected pose of any odometry pose is correction() * odometry.
// In a saved map from an unknown start (set_lost()), it first finds where
// it is: the index (map/floor_index.h: a descriptor per keyframe) gives a
// few candidate keyframes, a search over them at any yaw
// (map/floor_relocalizer.h) hypotheses, each verified like a closure (two
// keyframes agree); a candidate that does not verify is never taken. When
// exactly one place passes (two: the floor repeats far apart, no telling)
// it is confirmed by confirm_closures more on the frames that follow
// (confirm_failures failures in a row first: lost again, search on).
// Until then it adds no node and no keyframe, and correction() means nothing.
// Off the real-time path (it allocates); the firmware runs it on a
// low-priority thread fed by a ring.
#pragma once

#include <cstdint>
#include <unordered_map>
#include <vector>

#include "base/se2.h"
#include "map/floor_image.h"
#include "map/floor_index.h"
#include "map/floor_match.h"
#include "map/floor_relocalizer.h"
#include "map/packed_floor.h"
#include "map/pose_graph.h"

namespace suelo::map {

struct FloorMapParams {
    double node_spacing_m = 0.004;      // the caller feeds a frame this far apart (or 5 deg)
    double keyframe_spacing_m = 0.008;  // no keyframe closer than this to another
    double closure_radius_m = 0.012;    // keyframes this near the predicted pose are tried
    double recent_s = 5.0;              // ...when taken at least this long before
    size_t max_keyframes = 2000;        // the memory budget (cells^2 bytes each)
    MatchParams match;
    int tracking_search_cells = 4;  // coarse search once the map is tracked (a recent closure)
    double tracking_s = 1.0;        // "recent"
    double agree_m = 0.0005, agree_deg = 0.5;  // two keyframes' verdicts must agree this well
    // A repeating floor (or an ambiguous match) is matched only when the
    // prediction puts the other peak this many of its standard deviations
    // further away than the found one; the prediction's deviation grows
    // with the travel since the last closure (and has a floor).
    double ambiguity_sigmas = 4.0;
    double prediction_sigma_per_m = 0.003, prediction_sigma_min_m = 0.0003;
    // Edge standard deviations: odometry per metre driven (and a floor), a closure.
    double odom_sigma_per_m = 0.003, odom_sigma_min_m = 2e-5;
    double odom_yaw_sigma_per_m = 0.01, odom_yaw_sigma_min = 2e-4;  // rad per m, rad
    double closure_sigma_m = 1e-4, closure_sigma_yaw = 1e-3;
    // The graph is solved when a closure puts the robot this far from its
    // estimate (else the closure's edges wait for the next solve).
    double solve_m = 1e-4, solve_rad = 5e-4;  // a closure's sigma (0.1 mm), half its yaw one
    // An unknown start: the global search, and how a found place is confirmed.
    RelocalizeParams relocalize;
    IndexParams index;
    size_t index_candidates = 12;  // keyframes the index shortlists for the search
    int confirm_closures = 3, confirm_failures = 3;
    // A keyframe's floor is looked for elsewhere on the map this far from
    // it (a floor that repeats far apart must not be localized on).
    double repeat_exclude_m = 0.03;
};

struct MapStats {
    uint64_t frames = 0, attempts = 0, accepted = 0;
    uint64_t rejected_match = 0;     // no keyframe matched well enough
    uint64_t rejected_disagree = 0;  // the two keyframes disagreed
    uint64_t budget_full = 0;        // keyframes not kept for the budget
    uint64_t repetitive = 0;         // keyframes on a floor that repeats within the search
    uint64_t by_prediction =
        0;                // closures on such a floor, the prediction ruling the other peak out
    uint64_t solves = 0;  // graph optimizations (closures that moved the estimate)
    size_t keyframes = 0, nodes = 0;
    size_t bytes = 0;        // keyframe images
    size_t index_bytes = 0;  // their descriptors (map/floor_index.h)
    // An unknown start: global searches run, places they found that a
    // closure verified, confirmed (localized), refuted by what followed, and
    // searches where two places verified (a floor repeating far apart).
    uint64_t searches = 0, found = 0, localized = 0, refuted = 0, ambiguous = 0;
    int64_t localized_after_ns = -1;  // from the first frame to the first localization
};

struct Keyframe {
    size_t node = 0;
    int64_t t_ns = 0;
    PackedFloor image;        // the floor at 4 bits a cell (FloorMap::key_image())
    bool repetitive = false;  // FloorMatcher::self_similarity above the limit: always ambiguous
    FloorDescriptor descriptor{};  // the index's, of `image`
};

class FloorMap {
  public:
    FloorMap(const FloorGrid& grid, const FloorMapParams& p);
    // One frame: its time, odometry pose and the floor under it.
    void add(int64_t t_ns, const Se2& odom, const FloorImage& floor);
    // map pose = correction() * odometry pose.
    const Se2& correction() const { return correction_; }
    const MapStats& stats() const { return stats_; }
    const PoseGraph& graph() const { return graph_; }
    const std::vector<Keyframe>& keyframes() const { return keyframes_; }
    const FloorGrid& grid() const { return grid_; }
    // Keyframe k's floor unpacked (into one buffer: valid until the next call).
    const FloorImage& key_image(size_t k);
    // A keyframe from a saved map, at its (fixed) map pose.
    void add_fixed_keyframe(int64_t t_ns, const Se2& pose, const FloorImage& image);
    void add_fixed_keyframe(int64_t t_ns, const Se2& pose, const PackedFloor& image);
    // ...with what the map worked out when it made the keyframe (a map file
    // of version 3 on: map/map_file.h), not worked out again.
    void add_fixed_keyframe(int64_t t_ns, const Se2& pose, const PackedFloor& image,
                            const FloorDescriptor& descriptor, bool repetitive);
    // The robot is somewhere on the (loaded) map, where is unknown. False
    // (and nothing changes) when the grid is too small to search the map.
    bool set_lost();
    // correction() holds: a map of this run, a known start, or found.
    bool localized() const { return state_ == State::kLocalized; }

  private:
    enum class State : uint8_t { kLocalized, kLost, kConfirming };
    enum class Located : uint8_t { kOk, kTooFew, kNoMatch, kDisagree };
    static constexpr size_t kHypotheses = 6;
    Located locate(const Se2& at, int64_t before_ns, const FloorImage& floor, int radius,
                   size_t near[2], Se2 found[2]);
    bool try_closure(int64_t t_ns, size_t node, const FloorImage& floor, Se2& where);
    void relocalize(int64_t t_ns, const Se2& odom, const FloorImage& floor);
    // A place the global search leads to: its map pose, the fine match's
    // ZNCC there, whether it verified as a closure (with keyframes near).
    struct Place {
        Se2 at;
        double zncc = -1;
        bool verified = false;
        size_t near[2] = {0, 0};
    };
    enum class Found : uint8_t { kNone, kOne, kAmbiguous };
    void search(const Se2& odom, const FloorImage& floor);
    void prepare_search(size_t exclude_around);
    Found unique_place(const FloorImage& floor, Place& out);
    bool repeated(size_t keyframe);
    void confirm(int64_t t_ns, const Se2& odom, const FloorImage& floor);
    void index_keyframe(const Se2& at, const Keyframe* known);
    size_t shortlist(const FloorImage& floor);
    bool acceptable(const MatchResult& m, const Keyframe& kf);
    std::vector<size_t> candidates(const Se2& at, int64_t before_ns) const;
    void keep_keyframe(int64_t t_ns, size_t node, const FloorImage& floor);
    void mark_repetitive(Keyframe& k, const FloorImage& image);
    void reindex();
    int64_t cell_key(double x, double y) const;

    FloorGrid grid_;
    FloorMapParams p_;
    FloorMatcher matcher_;
    FloorRelocalizer relocalizer_;
    FloorIndex place_index_;
    std::vector<IndexCandidate> shortlist_;  // index_candidates
    PoseGraph graph_;
    std::vector<Keyframe> keyframes_;
    std::unordered_map<int64_t, std::vector<size_t>> index_;  // coarse cell -> keyframes
    Se2 correction_, last_odom_;
    bool have_node_ = false;
    int64_t last_closure_ns_ = INT64_MIN / 2;
    double since_closure_m_ = 0;  // odometry travel since the last closure
    State state_ = State::kLocalized;
    int confirmed_ = 0, failed_ = 0;
    int64_t first_ns_ = 0;
    std::vector<Se2> key_poses_;  // the search's view of the keyframes
    std::vector<uint8_t> key_skip_;
    std::vector<int8_t> key_repeated_;  // -1 not yet known, 0 unique, 1 its floor is elsewhere too
    RelocalizeHypothesis hypotheses_[kHypotheses];
    MapStats stats_;
    FloorImage key_scratch_;  // key_image()
};

}  // namespace suelo::map
