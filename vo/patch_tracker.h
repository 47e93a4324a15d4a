// Aligns each selected patch of the previous frame in the current one
// (thesis Eqs. 5.17-5.18, done coarse to fine and to sub-pixel precision):
//  1. integer zero-mean SAD search over +/- coarse_radius on the
//     half-resolution level, around the predicted shift, with a uniqueness
//     test (best against the best cost away from it); a brightness step
//     between the keyframe and the frame (a light step, auto-exposure,
//     flicker: the caller measures it) shifts the template instead of
//     swamping the cost;
//  2. integer zero-mean SAD refinement +/- 1 pixel at full resolution;
//  3. inverse-compositional Lucas-Kanade on the full-resolution patch, with
//     mean-normalized intensities (robust to exposure changes), in fixed
//     point: Q8 sub-pixel positions, integer sums, a 2x2 solve per step.
// Pure computation: no allocation, no I/O.
#pragma once

#include <cstdint>

#include "vo/image.h"
#include "vo/patch_selector.h"

namespace suelo::vo {

struct TrackerParams {
    int patch = 32;
    int coarse_radius = 7;     // half-resolution pixels: +/-14 at full resolution
    int predicted_radius = 3;  // tried first when the prediction is trusted
    int lk_iterations = 10;
    double uniqueness = 0.92;    // best SAD must be below this fraction of the runner-up
    double max_residual = 12.0;  // mean |error| per pixel after alignment, grey levels
};

enum class TrackStatus : uint8_t {
    kOk,
    kOutOfBounds,    // search window or refinement leaves the image
    kAmbiguous,      // failed the uniqueness test
    kNoConvergence,  // Lucas-Kanade did not settle or drifted off the SAD optimum
    kBadResidual,    // aligned, but does not look like the template
    kDegenerate,     // singular Hessian (no texture)
    kInconsistent,   // tracking back from the found position does not return
};

struct Track {
    double dx = 0.0, dy = 0.0;  // shift of the patch from previous to current frame, px
    double residual = 0.0;
    uint32_t best_sad = 0;
    bool coarse_at_edge = false;  // the coarse optimum lay on the search window's edge
    int brightness = 0;           // grey levels the current frame was taken to be brighter by
    int iterations = 0;           // of the sub-pixel refinement
    TrackStatus status = TrackStatus::kOutOfBounds;
};

// A frame and its half-resolution level.
struct Pyramid {
    ImageView level0;
    ImageView level1;
};

// The template side of the Lucas-Kanade refinement of one patch (its
// gradients and their sums, lk_gradients()): it depends on the keyframe
// only, so the keyframe computes it once for all the frames it is tracked
// into. gx/gy point at m * m values owned by the caller.
struct LkTemplate {
    const int16_t* gx = nullptr;
    const int16_t* gy = nullptr;
    int64_t sums[6] = {0, 0, 0, 0, 0, 0};
};

// Fills gx, gy (m * m each) and t for the m x m patch at (x, y) of prev.
// False when the patch's 1-pixel border leaves the image (t unusable).
bool make_lk_template(const ImageView& prev, int x, int y, int m, int16_t* gx, int16_t* gy,
                      LkTemplate& t);

// Tracks one patch. pred_dx/dy: predicted shift in full-resolution pixels.
// tmpl: the patch's precomputed template, or null to compute it here.
// brightness: grey levels the current frame is brighter by around the patch
// (BrightnessGrid); every step compares the template shifted by it.
Track track_patch(const Pyramid& prev, const Pyramid& cur, const Patch& patch, double pred_dx,
                  double pred_dy, const TrackerParams& p, const LkTemplate* tmpl = nullptr,
                  int brightness = 0);

// Steps 1-2 of track_patch alone: the integer shift (for aligners that
// refine it otherwise, vo/aligners.h).
struct IntegerMatch {
    int dx = 0, dy = 0;    // full-resolution pixels
    uint32_t sad = 0;      // its SAD, the template shifted by the brightness step
    bool at_edge = false;  // the coarse optimum lay on the search window's edge
};
// False when the search fails, with status kOutOfBounds or kAmbiguous.
bool search_integer(const Pyramid& prev, const Pyramid& cur, const Patch& patch, double pred_dx,
                    double pred_dy, const TrackerParams& p, int brightness, IntegerMatch& match,
                    TrackStatus& status);

// track_patch's last word on a refined track t that started from `match`:
// an answer over 1.5 px from it did not converge, one with a residual over
// p.max_residual does not look like the template. Also records the match.
void check_refined(Track& t, const IntegerMatch& match, const TrackerParams& p, int brightness);

// Forward-backward consistency: the found patch, searched for back in the
// previous frame (integer SAD, +/-2 px), must come back to within 1 px of
// where it started. Returns false for an inconsistent track.
bool check_backward(const ImageView& prev, const ImageView& cur, const Patch& patch, int m,
                    const Track& t);

// The same check on the half-resolution level, a quarter of the work: the
// found patch (m / 2 wide) searched back +/-2 there must come back to
// within one half-resolution pixel (2 px at full resolution).
bool check_backward_half(const Pyramid& prev, const Pyramid& cur, const Patch& patch, int m,
                         const Track& t);

// Sub-pixel refinement alone (step 3), from an integer start; exposed for tests.
// brightness: grey levels the current frame is brighter by (the search's
// estimate); the template is shifted by it, so that the residual measures
// the difference in texture, not the light.
Track refine_lk(const ImageView& prev, const ImageView& cur, int x, int y, int m, int start_dx,
                int start_dy, int iterations, const LkTemplate* tmpl = nullptr, int brightness = 0);

}  // namespace suelo::vo
