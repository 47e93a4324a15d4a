// The derivative-based aligners: gradient descent (thesis Eq. 2.60),
// Gauss-Newton forward additive and inverse compositional (Eqs. 2.62-2.65)
// and Levenberg-Marquardt (Eq. 2.66), on the cost of vo/align_cost.h.
#include <algorithm>
#include <cmath>

#include "vo/align_cost.h"

namespace suelo::vo::align {
namespace {

double largest(double a, double b) {
    return std::max(std::fabs(a), std::fabs(b));
}

void answer(Run& r, double dx, double dy, double cost, AlignStatus status) {
    r.res.dx = dx;
    r.res.dy = dy;
    r.res.cost = cost;
    r.res.status = status;
}

int pixels(const Run& r) {
    return r.s.m * r.s.m;
}

}  // namespace

// Eq. 2.60, x <- x - lambda grad f. The first lambda is the largest a
// quadratic with this Hessian's trace keeps stable; it grows by a quarter
// after each step that lowers the cost and halves after each that does not
// (the thesis: "a strategy to vary the value in each iteration").
void gradient_descent(Run& r) {
    double dx = r.prob.start_dx, dy = r.prob.start_dy;
    Normal cur;
    r.visit(dx, dy);
    if (!r.eval(dx, dy, Jacobian::kImage, cur))
        return answer(r, dx, dy, NAN, AlignStatus::kOutOfBounds);
    const double n = pixels(r);
    if (!(cur.hxx + cur.hyy > r.p.min_eigen * n))
        return answer(r, dx, dy, cur.cost, AlignStatus::kDegenerate);
    double lambda = n / (2.0 * (cur.hxx + cur.hyy));
    for (int it = 1; it <= r.p.descent_iterations; ++it) {
        r.res.iterations = it;
        const double sx = -lambda * 2.0 * cur.bx / n, sy = -lambda * 2.0 * cur.by / n;
        Normal next;
        if (r.in_window(dx + sx, dy + sy) && r.eval(dx + sx, dy + sy, Jacobian::kImage, next) &&
            next.cost < cur.cost) {
            dx += sx;
            dy += sy;
            cur = next;
            r.visit(dx, dy);
            lambda *= 1.25;
        } else {
            lambda *= 0.5;
        }
        if (largest(sx, sy) < r.p.step_tolerance)
            return answer(r, dx, dy, cur.cost, AlignStatus::kConverged);
    }
    answer(r, dx, dy, cur.cost, AlignStatus::kNotConverged);
}

// x <- x - H^-1 J^T r. Forward additive linearizes the frame at the current
// shift (its gradients, a new H each step); inverse compositional
// linearizes the template (H made once), and composing the inverse of its
// step is, for a translation, the same subtraction.
void gauss_newton(Run& r, Jacobian j) {
    double dx = r.prob.start_dx, dy = r.prob.start_dy;
    Normal cur;
    r.visit(dx, dy);
    if (!r.eval(dx, dy, j, cur)) return answer(r, dx, dy, NAN, AlignStatus::kOutOfBounds);
    for (int it = 1; it <= r.p.max_iterations; ++it) {
        double sx = 0, sy = 0;
        if (!newton_step(cur, pixels(r), r.p.min_eigen, sx, sy))
            return answer(r, dx, dy, cur.cost, AlignStatus::kDegenerate);
        r.res.iterations = it;
        if (!r.in_window(dx + sx, dy + sy))
            return answer(r, dx, dy, cur.cost, AlignStatus::kNotConverged);
        Normal next;
        if (!r.eval(dx + sx, dy + sy, j, next))
            return answer(r, dx, dy, cur.cost, AlignStatus::kOutOfBounds);
        dx += sx;
        dy += sy;
        cur = next;
        r.visit(dx, dy);
        if (largest(sx, sy) < r.p.step_tolerance)
            return answer(r, dx, dy, cur.cost, AlignStatus::kConverged);
    }
    answer(r, dx, dy, cur.cost, AlignStatus::kNotConverged);
}

// Eq. 2.66 with Marquardt's damping, (H + mu diag H) s = -b: a step that
// lowers the cost is taken and mu shrinks tenfold (towards Gauss-Newton),
// one that does not is refused and mu grows tenfold (towards a short
// gradient step). A patch without texture in both directions has no
// answer: kDegenerate, at the start.
void levenberg_marquardt(Run& r) {
    double dx = r.prob.start_dx, dy = r.prob.start_dy;
    Normal cur;
    r.visit(dx, dy);
    if (!r.eval(dx, dy, Jacobian::kImage, cur))
        return answer(r, dx, dy, NAN, AlignStatus::kOutOfBounds);
    double mu = 1e-3;
    for (int it = 1; it <= r.p.max_iterations; ++it) {
        if (!well_conditioned(cur, pixels(r), r.p.min_eigen))
            return answer(r, dx, dy, cur.cost, AlignStatus::kDegenerate);
        r.res.iterations = it;
        Normal damped = cur;
        damped.hxx *= 1.0 + mu;
        damped.hyy *= 1.0 + mu;
        double sx = 0, sy = 0;
        newton_step(damped, pixels(r), 0.0, sx, sy);
        Normal next;
        if (r.in_window(dx + sx, dy + sy) && r.eval(dx + sx, dy + sy, Jacobian::kImage, next) &&
            next.cost < cur.cost) {
            dx += sx;
            dy += sy;
            cur = next;
            r.visit(dx, dy);
            mu = std::max(mu / 10.0, 1e-9);
        } else {
            mu *= 10.0;
        }
        if (largest(sx, sy) < r.p.step_tolerance)
            return answer(r, dx, dy, cur.cost, AlignStatus::kConverged);
    }
    answer(r, dx, dy, cur.cost, AlignStatus::kNotConverged);
}

}  // namespace suelo::vo::align
