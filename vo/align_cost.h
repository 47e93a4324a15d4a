// The cost every alternative aligner minimizes (vo/aligners.h), and its
// Gauss-Newton pieces, in floating point. Internal to the aligners.
#pragma once

#include "vo/aligners.h"

namespace suelo::vo::align {

// Fills s from the m x m patch at (x, y) of prev raised by `brightness`
// (clamped to 0..255, as track_patch's template). False when the patch and
// its 1-pixel border leave the image, or m > kMaxAlignPatch.
bool prepare_template(const ImageView& prev, int x, int y, int m, int brightness, AlignScratch& s);

// Which Jacobian of the residual the sums carry: none (cost only), the
// template's (inverse compositional) or the frame's at the shift (forward).
enum class Jacobian { kNone, kTemplate, kImage };

// The cost at one shift with, when asked, the Gauss-Newton normal equations
// of its residual r (mean-removed for the zero-mean cost): b = sum J r,
// H = sum J J^T, both with J in grey/px. grad f = 2 b / n.
struct Normal {
    double cost = 0;
    double bx = 0, by = 0;
    double hxx = 0, hxy = 0, hyy = 0;
};

// The cost (and Normal) of the template of s at shift (dx, dy) into cur,
// the patch's top-left at (x, y). False when the shifted patch (and the
// pixel past it that bilinear sampling reads) leaves cur.
bool evaluate(const AlignScratch& s, const ImageView& cur, int x, int y, double dx, double dy,
              AlignCost cost, Jacobian j, Normal& out);

// Whether H's smaller eigenvalue per pixel (n pixels) reaches min_eigen.
bool well_conditioned(const Normal& nrm, int n, double min_eigen);

// The Gauss-Newton step -H^-1 b; false when H is not well_conditioned().
bool newton_step(const Normal& nrm, int n, double min_eigen, double& sx, double& sy);

// How the methods count: evaluations, and the window the shift must stay in.
struct Run {
    const AlignProblem& prob;
    const AlignParams& p;
    const AlignScratch& s;
    AlignPath* path;
    AlignResult res;
    bool eval(double dx, double dy, Jacobian j, Normal& out) {
        ++res.evaluations;
        return evaluate(s, prob.cur.level0, prob.x, prob.y, dx, dy, p.cost, j, out);
    }
    bool in_window(double dx, double dy) const;
    void visit(double dx, double dy) {
        if (path) path->add(dx, dy);
    }
};

// The methods (aligners_gradient.cpp, aligners_search.cpp); r.res is the answer.
void gradient_descent(Run& r);
void gauss_newton(Run& r, Jacobian j);  // kImage: forward additive, kTemplate: IC
void levenberg_marquardt(Run& r);
void exhaustive(Run& r);
void particle_swarm(Run& r);

}  // namespace suelo::vo::align
