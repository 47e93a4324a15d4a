// The patch aligners the thesis leaves open, behind one interface. Its
// method (Fig. 5.1, Eqs. 5.17-5.18) minimizes the photometric error of a
// patch over its shift "by an optimization algorithm (Gauss-Newton, PSO, LM,
// etc)", and its Sec. 2.2 describes particle swarm (Eqs. 2.58-2.59),
// gradient descent (Eq. 2.60), Gauss-Newton (Eqs. 2.62-2.65) and
// Levenberg-Marquardt (Eq. 2.66). Every method here minimizes the same cost
// of a pure translation p of the m x m template T into the current frame I,
// sampled bilinearly, per pixel:
//   SSD        (1/n) sum (I(x + p) - T(x))^2                  (Eq. 5.17 / n)
//   zero-mean  (1/n) sum ((I(x + p) - mean I) - (T(x) - mean T))^2
// The zero-mean cost is blind to a brightness offset between the frames, as
// the tracker's mean-normalized Lucas-Kanade is.
//
// kDefault is vo::track_patch itself (fixed point, NEON, its own zero-mean
// SAD search and inverse-compositional refinement); the others are
// floating point, for `suelo optimizers` and for `vo.aligner`.
// No allocation: the caller owns an AlignScratch.
#pragma once

#include <cstdint>

#include "vo/image.h"
#include "vo/patch_selector.h"
#include "vo/patch_tracker.h"

namespace suelo::vo {

enum class Aligner : uint8_t {
    kDefault,               // track_patch: coarse-to-fine SAD search + fixed-point IC
    kExhaustive,            // every integer shift, then a parabola per axis
    kGradientDescent,       // Eq. 2.60, step adapted to the cost
    kGaussNewton,           // forward additive: the frame's gradients, Eqs. 2.62-2.65
    kInverseCompositional,  // Gauss-Newton on the template's gradients (constant Hessian)
    kLevenbergMarquardt,    // Eq. 2.66, Marquardt's damping of the diagonal
    kParticleSwarm,         // Eqs. 2.58-2.59, seeded
};
constexpr int kAlignerCount = 7;

// The config spellings: default, exhaustive, gradient, gauss-newton,
// inverse-compositional, levenberg-marquardt, pso.
const char* aligner_name(Aligner a);
bool parse_aligner(const char* name, Aligner& out);

enum class AlignCost : uint8_t { kZeroMean, kSsd };
const char* align_cost_name(AlignCost c);  // zero-mean, ssd
bool parse_align_cost(const char* name, AlignCost& out);

enum class AlignStatus : uint8_t {
    kConverged,     // the last step (the swarm's best over 10 rounds) fell below the tolerance
    kNotConverged,  // iteration cap, left the search window, or (default) rejected
    kOutOfBounds,   // the patch left the image
    kDegenerate,    // too little texture to solve for the shift
};
const char* align_status_name(AlignStatus s);

constexpr int kMaxAlignPatch = 64;
constexpr int kMaxAlignRadius = 24;
constexpr int kMaxParticles = 64;

struct AlignParams {
    AlignCost cost = AlignCost::kZeroMean;
    int radius = 16;               // px: the shift stays within start +/- radius
    int max_iterations = 30;       // Gauss-Newton, IC, LM
    int descent_iterations = 200;  // gradient descent creeps: more
    int swarm_iterations = 60;     // particle swarm
    double step_tolerance = 0.01;  // px: converged below this step (swarm: its best's, 10x)
    double min_eigen = 1.0;        // (grey/px)^2 per pixel: a smaller Hessian is degenerate
    int particles = 24;            // <= kMaxParticles
    uint32_t seed = 1;             // the swarm's random numbers
    bool default_cost = true;      // kDefault: evaluate the cost at its answer (else NaN)
    TrackerParams tracker;         // kDefault's (coarse radius, iterations, thresholds)
};

struct AlignResult {
    double dx = 0.0, dy = 0.0;  // shift from the previous frame to the current, px
    double cost = 0.0;          // at (dx, dy), grey levels^2 per pixel
    int iterations = 0;
    int evaluations = 0;  // cost (or, default, SAD / LK) evaluations of the whole patch
    AlignStatus status = AlignStatus::kNotConverged;
    bool converged() const { return status == AlignStatus::kConverged; }
};

// The positions a method visits, for drawing (optional, caller-owned).
struct AlignPath {
    static constexpr int kMax = 128;
    double x[kMax], y[kMax];
    int count = 0;
    void add(double px, double py) {
        if (count == kMax) return;
        x[count] = px;
        y[count++] = py;
    }
};

// One patch to align: the m x m patch at (x, y) of prev, looked for in cur
// from the shift (start_dx, start_dy). brightness: grey levels the template
// is raised by first (the caller's estimate of a light step, as for
// track_patch). Only kDefault reads the half-resolution levels.
struct AlignProblem {
    Pyramid prev, cur;
    int x = 0, y = 0, m = 24;
    double start_dx = 0.0, start_dy = 0.0;
    int brightness = 0;
};

// The template as floats with its gradients: what every method reads.
struct AlignScratch {
    int m = 0;
    float t[kMaxAlignPatch * kMaxAlignPatch];
    float gx[kMaxAlignPatch * kMaxAlignPatch];  // central differences / 2, grey/px
    float gy[kMaxAlignPatch * kMaxAlignPatch];
    double sum_gx = 0, sum_gy = 0, sum_gxx = 0, sum_gxy = 0, sum_gyy = 0;
};

AlignResult align_patch(Aligner method, const AlignProblem& prob, const AlignParams& p,
                        AlignScratch& scratch, AlignPath* path = nullptr);

// The cost at one shift (NaN when it leaves the image), e.g. to draw it.
double align_cost(const AlignProblem& prob, AlignCost cost, double dx, double dy,
                  AlignScratch& scratch);

// track_patch with its step 3 done by `method` (not kDefault): the same
// integer search, then align_patch from its integer optimum within +/-2 px
// (p.radius is not used), then track_patch's checks; the residual is the
// RMS of the cost. brightness: as track_patch's.
Track track_patch_aligned(Aligner method, const AlignParams& ap, AlignScratch& scratch,
                          const Pyramid& prev, const Pyramid& cur, const Patch& patch,
                          double pred_dx, double pred_dy, const TrackerParams& p,
                          int brightness = 0);

}  // namespace suelo::vo
