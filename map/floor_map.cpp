#include "map/floor_map.h"

#include <algorithm>
#include <cmath>

namespace suelo::map {
namespace {

constexpr double kIndexCell = 0.01;  // m: the spatial index's cells

double distance(const Se2& a, const Se2& b) {
    return std::hypot(a.x - b.x, a.y - b.y);
}

}  // namespace

FloorMap::FloorMap(const FloorGrid& grid, const FloorMapParams& p)
    : grid_(grid), p_(p), matcher_(grid, p.match) {
    keyframes_.reserve(p.max_keyframes);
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
    ++stats_.frames;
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
    if (try_closure(t_ns, node, floor)) {
        graph_.optimize();
        correction_ = compose(graph_.node(node), inverse(odom));
        reindex();
    }
    keep_keyframe(t_ns, node, floor);
    stats_.nodes = graph_.nodes();
}

// Aligns the frame with the two nearest earlier keyframes; both must match
// and agree on the frame's map pose. Adds their closures when they do.
bool FloorMap::try_closure(int64_t t_ns, size_t node, const FloorImage& floor) {
    const Se2 at = graph_.node(node);
    const int64_t before = t_ns - static_cast<int64_t>(p_.recent_s * 1e9);
    const std::vector<size_t> near = candidates(at, before);
    if (near.size() < 2) return false;
    ++stats_.attempts;
    const bool tracking = t_ns - last_closure_ns_ < static_cast<int64_t>(p_.tracking_s * 1e9);
    const int radius = tracking ? p_.tracking_search_cells : 0;
    Se2 found[2];
    for (int i = 0; i < 2; ++i) {
        const Keyframe& kf = keyframes_[near[i]];
        const Se2 key_pose = graph_.node(kf.node);
        const MatchResult m = matcher_.match(kf.image, floor, between(key_pose, at), radius);
        if (!acceptable(m, kf)) {
            ++stats_.rejected_match;
            return false;
        }
        found[i] = compose(key_pose, m.key_from_current);
    }
    const double dyaw = std::remainder(found[0].yaw - found[1].yaw, 2 * M_PI);
    if (distance(found[0], found[1]) > p_.agree_m || std::fabs(dyaw) > p_.agree_deg * M_PI / 180) {
        ++stats_.rejected_disagree;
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
    return true;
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
    keyframes_.push_back(Keyframe{node, t_ns, floor, false});
    mark_repetitive(keyframes_.back());
    index_[cell_key(at.x, at.y)].push_back(keyframes_.size() - 1);
    stats_.keyframes = keyframes_.size();
    stats_.bytes += floor.pixels.size();
}

void FloorMap::mark_repetitive(Keyframe& k) {
    k.repetitive = matcher_.self_similarity(k.image) > p_.match.max_self_similarity;
    if (k.repetitive) ++stats_.repetitive;
}

void FloorMap::add_fixed_keyframe(int64_t t_ns, const Se2& pose, const FloorImage& image) {
    const size_t node = graph_.add_node(pose, true);
    keyframes_.push_back(Keyframe{node, t_ns, image, false});
    mark_repetitive(keyframes_.back());
    index_[cell_key(pose.x, pose.y)].push_back(keyframes_.size() - 1);
    stats_.keyframes = keyframes_.size();
    stats_.bytes += image.pixels.size();
}

}  // namespace suelo::map
