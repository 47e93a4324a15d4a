// The floor map's index for global localization: a compact descriptor of
// each keyframe, computed once when the keyframe is made and stored in the
// map file (48 bytes against its 6.3 KB of floor), and a search that
// returns the few keyframes whose descriptors are nearest the current
// floor's. The candidates are a shortlist, never a verdict: the relocalizer
// and the fine matcher (map/floor_relocalizer.h, map/floor_match.h) align
// the floor with them at any yaw, and the map verifies and confirms.
//  - Rotation: the descriptor is the floor (blurred over 2 mm boxes, zero
//    mean, unit deviation) sampled on rings about a centre: per ring its
//    mean and the magnitudes of its first angular harmonics, which do not
//    change when the floor turns about that centre.
//  - Translation: a keyframe's descriptor is taken about its centre; the
//    current floor's about a grid of centres +-offset_steps x offset_step_m
//    about its own, since the nearest keyframe lies a few millimetres away.
//    The search scores every keyframe against every one of them.
// The search is a scan of the descriptors (48 multiply-adds a keyframe per
// centre, 3900 a keyframe: 500 times fewer than the search at any yaw it
// spares), with no float copy of the keyframes in memory.
// Pure computation: search() and describe() allocate nothing; add()
// allocates (a keyframe made, or loaded).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "map/floor_image.h"

namespace suelo::map {

constexpr int kIndexRings = 12, kIndexHarmonics = 4;  // harmonic 0: the ring's mean
constexpr size_t kDescriptorBytes = kIndexRings * kIndexHarmonics;
// Components within +-kDescriptorMax (the scan sums their products in
// 16 bits on ARM); the map file refuses others.
constexpr int8_t kDescriptorMax = 63;
using FloorDescriptor = std::array<int8_t, kDescriptorBytes>;

struct IndexParams {
    double ring_step_m = 0.0015;   // ring i has radius (i + 1) ring steps (less on a small grid)
    double offset_step_m = 0.001;  // the current floor's centres...
    int offset_steps = 4;          // ...+- this many steps a side (81)
    double blur_m = 0.002;         // box the floor is averaged over first
};

struct IndexCandidate {
    size_t keyframe = 0;
    int32_t score = INT32_MIN;  // descriptor dot product (higher: nearer)
};

class FloorIndex {
  public:
    FloorIndex(const FloorGrid& grid, const IndexParams& p);
    // The grid holds every ring about every centre (else nothing is found).
    bool usable() const { return usable_; }
    // A keyframe's descriptor, about the grid's centre.
    void describe(const FloorImage& img, FloorDescriptor& out);
    void add(const FloorDescriptor& d) {
        descriptors_.insert(descriptors_.end(), d.begin(), d.end());
    }
    size_t size() const { return descriptors_.size() / kDescriptorBytes; }
    size_t bytes() const { return descriptors_.size(); }
    const int8_t* descriptor(size_t k) const { return &descriptors_[k * kDescriptorBytes]; }
    // Up to `max` keyframes (not `skip`ped; null: none), best first, for
    // the floor `cur`. Returns how many were written. Deterministic: ties
    // go to the keyframe added first.
    size_t search(const FloorImage& cur, const uint8_t* skip, IndexCandidate* out, size_t max);

  private:
    void blur(const FloorImage& img);
    void describe_at(double dc, double dr, int8_t* out) const;

    FloorGrid grid_;
    IndexParams p_;
    bool usable_ = false;
    int box_ = 4;              // blur box, cells
    double ring_cells_ = 0;    // ring step, cells
    double offset_cells_ = 0;  // centre step, cells
    int centres_ = 0;
    std::vector<float> ring_dx_, ring_dy_;  // per ring per angle: the point about a centre
    std::vector<float> cos_, sin_;          // per harmonic per angle
    std::vector<float> blurred_;            // cells^2
    std::vector<int32_t> sum_, count_;      // (cells + 1)^2 integral images
    std::vector<int8_t> queries_;           // centres x kDescriptorBytes
    std::vector<int8_t> descriptors_;       // keyframes x kDescriptorBytes
};

}  // namespace suelo::map
