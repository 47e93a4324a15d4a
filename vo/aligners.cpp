#include "vo/aligners.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "vo/align_cost.h"

namespace suelo::vo {
namespace {

const char* const kAlignerNames[kAlignerCount] = {"default",
                                                  "exhaustive",
                                                  "gradient",
                                                  "gauss-newton",
                                                  "inverse-compositional",
                                                  "levenberg-marquardt",
                                                  "pso"};

AlignStatus from_track(TrackStatus s) {
    switch (s) {
        case TrackStatus::kOk:
            return AlignStatus::kConverged;
        case TrackStatus::kOutOfBounds:
            return AlignStatus::kOutOfBounds;
        case TrackStatus::kDegenerate:
            return AlignStatus::kDegenerate;
        default:
            return AlignStatus::kNotConverged;
    }
}

// track_patch as an aligner. Its evaluations: the coarse window at half
// resolution (quarter-size patches), the 3 x 3 at full, one per LK step.
AlignResult align_default(const AlignProblem& prob, const AlignParams& p, AlignScratch& scratch,
                          AlignPath* path) {
    TrackerParams tp = p.tracker;
    tp.patch = prob.m;
    const Patch patch{prob.x, prob.y, 0, 0.0};
    const Track t = track_patch(prob.prev, prob.cur, patch, prob.start_dx, prob.start_dy, tp,
                                nullptr, prob.brightness);
    AlignResult res;
    res.dx = t.dx;
    res.dy = t.dy;
    res.status = from_track(t.status);
    res.iterations = t.iterations;
    const int side = 2 * std::min(tp.coarse_radius, 16) + 1;
    res.evaluations = t.status == TrackStatus::kOutOfBounds && t.iterations == 0
                          ? 0
                          : side * side + 9 + t.iterations;
    res.cost = p.default_cost ? align_cost(prob, p.cost, t.dx, t.dy, scratch) : NAN;
    if (path) {
        path->add(prob.start_dx, prob.start_dy);
        path->add(t.dx, t.dy);
    }
    return res;
}

}  // namespace

const char* aligner_name(Aligner a) {
    return kAlignerNames[static_cast<int>(a)];
}

bool parse_aligner(const char* name, Aligner& out) {
    for (int i = 0; i < kAlignerCount; ++i)
        if (std::strcmp(name, kAlignerNames[i]) == 0) {
            out = static_cast<Aligner>(i);
            return true;
        }
    return false;
}

const char* align_cost_name(AlignCost c) {
    return c == AlignCost::kSsd ? "ssd" : "zero-mean";
}

bool parse_align_cost(const char* name, AlignCost& out) {
    if (std::strcmp(name, "ssd") == 0)
        out = AlignCost::kSsd;
    else if (std::strcmp(name, "zero-mean") == 0)
        out = AlignCost::kZeroMean;
    else
        return false;
    return true;
}

const char* align_status_name(AlignStatus s) {
    static const char* const kNames[] = {"converged", "not converged", "out of bounds",
                                         "degenerate"};
    return kNames[static_cast<int>(s)];
}

AlignResult align_patch(Aligner method, const AlignProblem& prob, const AlignParams& p,
                        AlignScratch& scratch, AlignPath* path) {
    if (method == Aligner::kDefault) return align_default(prob, p, scratch, path);
    align::Run run{prob, p, scratch, path, AlignResult{}};
    run.res.dx = prob.start_dx;
    run.res.dy = prob.start_dy;
    run.res.cost = NAN;
    if (!align::prepare_template(prob.prev.level0, prob.x, prob.y, prob.m, prob.brightness,
                                 scratch)) {
        run.res.status = AlignStatus::kOutOfBounds;
        return run.res;
    }
    switch (method) {
        case Aligner::kExhaustive:
            align::exhaustive(run);
            break;
        case Aligner::kGradientDescent:
            align::gradient_descent(run);
            break;
        case Aligner::kGaussNewton:
            align::gauss_newton(run, align::Jacobian::kImage);
            break;
        case Aligner::kInverseCompositional:
            align::gauss_newton(run, align::Jacobian::kTemplate);
            break;
        case Aligner::kLevenbergMarquardt:
            align::levenberg_marquardt(run);
            break;
        case Aligner::kParticleSwarm:
            align::particle_swarm(run);
            break;
        case Aligner::kDefault:
            break;
    }
    return run.res;
}

double align_cost(const AlignProblem& prob, AlignCost cost, double dx, double dy,
                  AlignScratch& scratch) {
    align::Normal nrm;
    if (!align::prepare_template(prob.prev.level0, prob.x, prob.y, prob.m, prob.brightness,
                                 scratch) ||
        !align::evaluate(scratch, prob.cur.level0, prob.x, prob.y, dx, dy, cost,
                         align::Jacobian::kNone, nrm))
        return NAN;
    return nrm.cost;
}

Track track_patch_aligned(Aligner method, const AlignParams& ap, AlignScratch& scratch,
                          const Pyramid& prev, const Pyramid& cur, const Patch& patch,
                          double pred_dx, double pred_dy, const TrackerParams& p, int brightness) {
    Track out;
    out.brightness = brightness;
    IntegerMatch match;
    if (!search_integer(prev, cur, patch, pred_dx, pred_dy, p, brightness, match, out.status))
        return out;
    AlignParams local = ap;
    local.radius = 2;
    const AlignProblem prob{prev,
                            cur,
                            patch.x,
                            patch.y,
                            p.patch,
                            static_cast<double>(match.dx),
                            static_cast<double>(match.dy),
                            brightness};
    const AlignResult r = align_patch(method, prob, local, scratch);
    out.dx = r.dx;
    out.dy = r.dy;
    out.residual = std::sqrt(r.cost);
    out.iterations = r.iterations;
    out.status = r.status == AlignStatus::kConverged     ? TrackStatus::kOk
                 : r.status == AlignStatus::kOutOfBounds ? TrackStatus::kOutOfBounds
                 : r.status == AlignStatus::kDegenerate  ? TrackStatus::kDegenerate
                                                         : TrackStatus::kNoConvergence;
    check_refined(out, match, p, brightness);
    return out;
}

}  // namespace suelo::vo
