#include "map/floor_map.h"

#include <algorithm>
#include <cmath>

namespace suelo::map {
namespace {

constexpr double kIndexCell = 0.01;    // m: the spatial index's cells
constexpr double kNoPrediction = 1e9;  // m "since the last closure": none

double distance(const Se2& a, const Se2& b) {
    return std::hypot(a.x - b.x, a.y - b.y);
}

}  // namespace

FloorMap::FloorMap(const FloorGrid& grid, const FloorMapParams& p)
    : grid_(grid),
      p_(p),
      matcher_(grid, p.match),
      relocalizer_(grid, p.relocalize),
      place_index_(grid, p.index),
      shortlist_(p.index_candidates) {
    keyframes_.reserve(p.max_keyframes);
    key_scratch_.pixels.assign(static_cast<size_t>(grid.cells) * grid.cells, 0);
}

const FloorImage& FloorMap::key_image(size_t k) {
    unpack_floor(keyframes_[k].image, key_scratch_);
    return key_scratch_;
}

int64_t FloorMap::cell_key(double x, double y) const {
    const int64_t cx = static_cast<int64_t>(std::floor(x / kIndexCell));
    const int64_t cy = static_cast<int64_t>(std::floor(y / kIndexCell));
    // In unsigned arithmetic: shifting a negative cx is undefined (UBSan).
    return static_cast<int64_t>((static_cast<uint64_t>(cx) << 32) ^
                                (static_cast<uint64_t>(cy) & 0xffffffffu));
}

void FloorMap::reindex() {
    index_.clear();
    for (size_t k = 0; k < keyframes_.size(); ++k) {
        const Se2& at = graph_.node(keyframes_[k].node);
        index_[cell_key(at.x, at.y)].push_back(k);
    }
}

// Keyframes within closure_radius of `at` taken before `before_ns`, nearest first.
std::vector<size_t> FloorMap::candidates(const Se2& at, int64_t before_ns) const {
    std::vector<std::pair<double, size_t>> near;
    const int reach = static_cast<int>(std::ceil(p_.closure_radius_m / kIndexCell));
    for (int dx = -reach; dx <= reach; ++dx)
        for (int dy = -reach; dy <= reach; ++dy) {
            const auto it = index_.find(cell_key(at.x + dx * kIndexCell, at.y + dy * kIndexCell));
            if (it == index_.end()) continue;
            for (size_t k : it->second) {
                const double d = distance(graph_.node(keyframes_[k].node), at);
                if (d <= p_.closure_radius_m && keyframes_[k].t_ns < before_ns)
                    near.emplace_back(d, k);
            }
        }
    std::sort(near.begin(), near.end());
    std::vector<size_t> out;
    for (const auto& n : near)
        out.push_back(n.second);
    return out;
}

void FloorMap::add(int64_t t_ns, const Se2& odom, const FloorImage& floor) {
    if (stats_.frames++ == 0) first_ns_ = t_ns;
    if (state_ != State::kLocalized) {
        relocalize(t_ns, odom, floor);
        if (state_ != State::kLocalized) return;
    }
    const size_t node = graph_.add_node(compose(correction_, odom), graph_.nodes() == 0);
    if (have_node_) {
        GraphEdge e;
        e.from = node - 1;
        e.to = node;
        e.measured = between(last_odom_, odom);
        const double d = std::hypot(e.measured.x, e.measured.y);
        since_closure_m_ += d;
        e.sigma_xy = std::max(p_.odom_sigma_min_m, p_.odom_sigma_per_m * d);
        e.sigma_yaw = std::max(p_.odom_yaw_sigma_min, p_.odom_yaw_sigma_per_m * d);
        graph_.add_edge(e);
    }
    have_node_ = true;
    last_odom_ = odom;
    Se2 found;
    // A closure that agrees with the estimate moves nothing worth solving
    // the whole graph for (its edges stay in for the next solve): the
    // solve per closure would grow with the nodes, quadratic over a run.
    if (try_closure(t_ns, node, floor, found) &&
        (distance(found, graph_.node(node)) > p_.solve_m ||
         std::fabs(std::remainder(found.yaw - graph_.node(node).yaw, 2 * M_PI)) > p_.solve_rad)) {
        graph_.optimize();
        ++stats_.solves;
        correction_ = compose(graph_.node(node), inverse(odom));
        reindex();
    }
    keep_keyframe(t_ns, node, floor);
    stats_.nodes = graph_.nodes();
}

// Aligns `floor` with the two keyframes nearest the map pose `at` taken
// before before_ns: both must match and agree on the frame's map pose
// (found[i], keyframe near[i]).
FloorMap::Located FloorMap::locate(const Se2& at, int64_t before_ns, const FloorImage& floor,
                                   int radius, size_t near[2], Se2 found[2]) {
    const std::vector<size_t> close = candidates(at, before_ns);
    if (close.size() < 2) return Located::kTooFew;
    for (int i = 0; i < 2; ++i) {
        near[i] = close[i];
        const Keyframe& kf = keyframes_[close[i]];
        const Se2 key_pose = graph_.node(kf.node);
        const MatchResult m =
            matcher_.match(key_image(close[i]), floor, between(key_pose, at), radius);
        if (!acceptable(m, kf)) return Located::kNoMatch;
        found[i] = compose(key_pose, m.key_from_current);
    }
    const double dyaw = std::remainder(found[0].yaw - found[1].yaw, 2 * M_PI);
    if (distance(found[0], found[1]) > p_.agree_m || std::fabs(dyaw) > p_.agree_deg * M_PI / 180)
        return Located::kDisagree;
    return Located::kOk;
}

// An earlier pass over this floor: the two closures, when they agree.
bool FloorMap::try_closure(int64_t t_ns, size_t node, const FloorImage& floor, Se2& where) {
    const Se2 at = graph_.node(node);
    const int64_t before = t_ns - static_cast<int64_t>(p_.recent_s * 1e9);
    const bool tracking = t_ns - last_closure_ns_ < static_cast<int64_t>(p_.tracking_s * 1e9);
    size_t near[2];
    Se2 found[2];
    const Located l =
        locate(at, before, floor, tracking ? p_.tracking_search_cells : 0, near, found);
    if (l == Located::kTooFew) return false;
    ++stats_.attempts;
    if (l != Located::kOk) {
        ++(l == Located::kNoMatch ? stats_.rejected_match : stats_.rejected_disagree);
        return false;
    }
    for (int i = 0; i < 2; ++i) {
        GraphEdge e;
        e.from = keyframes_[near[i]].node;
        e.to = node;
        e.measured = between(graph_.node(e.from), found[i]);
        e.sigma_xy = p_.closure_sigma_m;
        e.sigma_yaw = p_.closure_sigma_yaw;
        graph_.add_edge(e);
    }
    ++stats_.accepted;
    last_closure_ns_ = t_ns;
    since_closure_m_ = 0;
    where = found[0];
    return true;
}

bool FloorMap::set_lost() {
    if (!relocalizer_.usable() || !place_index_.usable() || shortlist_.empty()) return false;
    state_ = State::kLost;
    have_node_ = false;
    // No prediction to rule a repeating floor's other periods out: its
    // keyframes never match until the place is confirmed.
    since_closure_m_ = kNoPrediction;
    return true;
}

void FloorMap::relocalize(int64_t t_ns, const Se2& odom, const FloorImage& floor) {
    if (state_ == State::kLost)
        search(odom, floor);
    else
        confirm(t_ns, odom, floor);
}

// Every keyframe at any yaw; the best places verified as closures are.
// Exactly one place may pass, clearly better matched than any other, and
// its keyframes' floor must be nowhere else on the map: a floor that
// repeats far apart (a pattern's tiles, a printed laminate) passes at each
// copy, and no search tells them apart.
void FloorMap::search(const Se2& odom, const FloorImage& floor) {
    ++stats_.searches;
    prepare_search(SIZE_MAX);
    Place place;
    const Found f = unique_place(floor, place);
    if (f == Found::kNone) return;
    if (f == Found::kAmbiguous || repeated(place.near[0]) || repeated(place.near[1])) {
        ++stats_.ambiguous;
        return;
    }
    ++stats_.found;
    correction_ = compose(place.at, inverse(odom));
    state_ = State::kConfirming;
    confirmed_ = failed_ = 0;
}

// The keyframes' poses for the search; repeating ones skipped, and those
// within repeat_exclude_m of keyframe `exclude_around` (SIZE_MAX: none).
void FloorMap::prepare_search(size_t exclude_around) {
    key_poses_.resize(keyframes_.size());
    key_skip_.resize(keyframes_.size());
    for (size_t k = 0; k < keyframes_.size(); ++k) {
        key_poses_[k] = graph_.node(keyframes_[k].node);
        key_skip_[k] = keyframes_[k].repetitive;
    }
    if (exclude_around == SIZE_MAX) return;
    const Se2 around = key_poses_[exclude_around];
    for (size_t k = 0; k < keyframes_.size(); ++k)
        if (distance(key_poses_[k], around) < p_.repeat_exclude_m) key_skip_[k] = 1;
}

// The places the search's hypotheses lead to, refined and verified: one
// verified place whose match beats every other place's by the
// distinctness the matcher asks of a peak, or none, or ambiguous.
FloorMap::Found FloorMap::unique_place(const FloorImage& floor, Place& out) {
    const size_t n = shortlist(floor);
    Place places[kHypotheses];
    size_t count = 0;
    for (size_t i = 0; i < n; ++i) {
        const MatchResult m =
            matcher_.match(key_image(hypotheses_[i].keyframe), floor,
                           hypotheses_[i].key_from_current, p_.tracking_search_cells);
        if (m.zncc <= -1) continue;
        Place c;
        c.at = compose(key_poses_[hypotheses_[i].keyframe], m.key_from_current);
        c.zncc = m.zncc;
        Se2 found[2];
        c.verified =
            m.zncc >= p_.match.min_zncc &&
            locate(c.at, INT64_MAX, floor, p_.tracking_search_cells, c.near, found) == Located::kOk;
        if (c.verified) c.at = found[0];
        size_t j = 0;
        while (j < count && !relocalizer_.same_place(places[j].at, c.at))
            ++j;
        if (j == count)
            places[count++] = c;
        else if (c.verified && !places[j].verified)
            places[j] = c;
        else
            places[j].zncc = std::max(places[j].zncc, c.zncc);
    }
    size_t best = count;
    for (size_t j = 0; j < count; ++j)
        if (places[j].verified && (best == count || places[j].zncc > places[best].zncc)) best = j;
    if (best == count) return Found::kNone;
    double other = -1;
    for (size_t j = 0; j < count; ++j) {
        if (j == best) continue;
        if (places[j].verified) return Found::kAmbiguous;
        other = std::max(other, places[j].zncc);
    }
    if (1 - other < p_.match.min_distinctness * (1 - places[best].zncc)) return Found::kAmbiguous;
    out = places[best];
    return Found::kOne;
}

// The index's candidates searched at any yaw: hypotheses_, best first.
size_t FloorMap::shortlist(const FloorImage& floor) {
    const size_t n =
        place_index_.search(floor, key_skip_.data(), shortlist_.data(), shortlist_.size());
    relocalizer_.prepare(floor);
    size_t found = 0;
    for (size_t i = 0; i < n; ++i) {
        RelocalizeHypothesis h;
        const size_t k = shortlist_[i].keyframe;
        if (relocalizer_.peak(key_image(k), k, h))
            found = relocalizer_.keep(h, key_poses_.data(), hypotheses_, found, kHypotheses);
    }
    return found;
}

// Whether keyframe k's floor verifies somewhere else on the map (a search
// with it, its surroundings left out); worked out once per keyframe.
bool FloorMap::repeated(size_t k) {
    key_repeated_.resize(keyframes_.size(), -1);
    if (key_repeated_[k] < 0) {
        prepare_search(k);
        Place elsewhere;
        key_repeated_[k] = unique_place(FloorImage{key_image(k)}, elsewhere) != Found::kNone;
    }
    return key_repeated_[k] > 0;
}

// The place found, seen again where the odometry says the robot went.
void FloorMap::confirm(int64_t t_ns, const Se2& odom, const FloorImage& floor) {
    size_t near[2];
    Se2 found[2];
    if (locate(compose(correction_, odom), INT64_MAX, floor, p_.tracking_search_cells, near,
               found) == Located::kOk) {
        correction_ = compose(found[0], inverse(odom));
        failed_ = 0;
        if (++confirmed_ < p_.confirm_closures) return;
        state_ = State::kLocalized;
        ++stats_.localized;
        if (stats_.localized_after_ns < 0) stats_.localized_after_ns = t_ns - first_ns_;
        last_closure_ns_ = t_ns;
        since_closure_m_ = 0;
        return;
    }
    if (++failed_ < p_.confirm_failures) return;
    set_lost();
    ++stats_.refuted;
}

// A match is taken when it is good and unique; on a floor that repeats
// (or a match with a second peak as good) only when the prediction, at its
// uncertainty since the last closure, rules the other peak out.
bool FloorMap::acceptable(const MatchResult& m, const Keyframe& kf) {
    const bool aligned = m.ok() || m.status == MatchStatus::kAmbiguous;
    if (!aligned || m.zncc < p_.match.min_zncc) return false;
    if (m.ok() && !kf.repetitive) return true;
    const double sigma =
        std::max(p_.prediction_sigma_min_m, p_.prediction_sigma_per_m * since_closure_m_);
    if (m.second_offset_m - m.offset_m < p_.ambiguity_sigmas * sigma) return false;
    ++stats_.by_prediction;
    return true;
}

void FloorMap::keep_keyframe(int64_t t_ns, size_t node, const FloorImage& floor) {
    const Se2 at = graph_.node(node);
    const std::vector<size_t> near = candidates(at, INT64_MAX);
    if (!near.empty() &&
        distance(graph_.node(keyframes_[near[0]].node), at) < p_.keyframe_spacing_m)
        return;
    if (keyframes_.size() >= p_.max_keyframes) {
        ++stats_.budget_full;
        return;
    }
    keyframes_.push_back(Keyframe{node, t_ns, PackedFloor{}, false, {}});
    pack_floor(floor, keyframes_.back().image);
    index_keyframe(at, nullptr);
}

// The keyframe just added: its repetition and descriptor (worked out on
// the floor as the map keeps it, packed, unless `known`), the spatial
// index and the place index.
void FloorMap::index_keyframe(const Se2& at, const Keyframe* known) {
    Keyframe& k = keyframes_.back();
    if (known) {
        k.repetitive = known->repetitive;
        k.descriptor = known->descriptor;
        stats_.repetitive += k.repetitive;
    } else {
        const FloorImage& kept = key_image(keyframes_.size() - 1);
        mark_repetitive(k, kept);
        place_index_.describe(kept, k.descriptor);
    }
    index_[cell_key(at.x, at.y)].push_back(keyframes_.size() - 1);
    place_index_.add(k.descriptor);
    stats_.keyframes = keyframes_.size();
    stats_.bytes += k.image.bytes();
    stats_.index_bytes = place_index_.bytes();
}

void FloorMap::mark_repetitive(Keyframe& k, const FloorImage& image) {
    k.repetitive = matcher_.self_similarity(image) > p_.match.max_self_similarity;
    if (k.repetitive) ++stats_.repetitive;
}

void FloorMap::add_fixed_keyframe(int64_t t_ns, const Se2& pose, const FloorImage& image) {
    PackedFloor packed;
    pack_floor(image, packed);
    add_fixed_keyframe(t_ns, pose, packed);
}

void FloorMap::add_fixed_keyframe(int64_t t_ns, const Se2& pose, const PackedFloor& image) {
    const size_t node = graph_.add_node(pose, true);
    keyframes_.push_back(Keyframe{node, t_ns, image, false, {}});
    index_keyframe(pose, nullptr);
}

void FloorMap::add_fixed_keyframe(int64_t t_ns, const Se2& pose, const PackedFloor& image,
                                  const FloorDescriptor& descriptor, bool repetitive) {
    const size_t node = graph_.add_node(pose, true);
    keyframes_.push_back(Keyframe{node, t_ns, image, repetitive, descriptor});
    index_keyframe(pose, &keyframes_.back());
}

}  // namespace suelo::map
