// The derivative-free aligners: every integer shift of the window (with a
// parabola through the optimum's neighbours per axis for the sub-pixel
// part), and the particle swarm of the thesis's Eqs. 2.58-2.59.
#include <algorithm>
#include <cmath>

#include "vo/align_cost.h"

namespace suelo::vo::align {
namespace {

double cost_at(Run& r, double dx, double dy) {
    Normal nrm;
    return r.eval(dx, dy, Jacobian::kNone, nrm) ? nrm.cost : INFINITY;
}

// The vertex of the parabola through three equally spaced costs, relative
// to the middle one (within half a step: the middle one is the least).
double parabola(double before, double mid, double after) {
    const double curvature = before - 2.0 * mid + after;
    if (!(curvature > 0) || !std::isfinite(curvature)) return 0.0;
    return std::clamp(0.5 * (before - after) / curvature, -0.5, 0.5);
}

// splitmix64: small, seeded, the same on every machine.
struct Rng {
    uint64_t state;
    double uniform() {  // [0, 1)
        uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
        return static_cast<double>((z ^ (z >> 31)) >> 11) * 0x1.0p-53;
    }
};

}  // namespace

void exhaustive(Run& r) {
    const int rad = std::clamp(r.p.radius, 1, kMaxAlignRadius), side = 2 * rad + 1;
    const int cx = static_cast<int>(std::lround(r.prob.start_dx)),
              cy = static_cast<int>(std::lround(r.prob.start_dy));
    double costs[(2 * kMaxAlignRadius + 1) * (2 * kMaxAlignRadius + 1)];
    int best = 0;
    for (int i = 0; i < side * side; ++i) {
        costs[i] = cost_at(r, cx + i % side - rad, cy + i / side - rad);
        if (costs[i] < costs[best]) best = i;
    }
    r.res.iterations = 1;
    r.visit(r.prob.start_dx, r.prob.start_dy);
    if (!std::isfinite(costs[best])) {
        r.res.dx = r.prob.start_dx;
        r.res.dy = r.prob.start_dy;
        r.res.cost = NAN;
        r.res.status = AlignStatus::kOutOfBounds;
        return;
    }
    const int bx = best % side, by = best / side;
    const bool inner_x = bx > 0 && bx<side - 1, inner_y = by> 0 && by < side - 1;
    const double sx = inner_x ? parabola(costs[best - 1], costs[best], costs[best + 1]) : 0.0;
    const double sy = inner_y ? parabola(costs[best - side], costs[best], costs[best + side]) : 0.0;
    r.visit(cx + bx - rad, cy + by - rad);
    r.res.dx = cx + bx - rad + sx;
    r.res.dy = cy + by - rad + sy;
    r.visit(r.res.dx, r.res.dy);
    const double at = cost_at(r, r.res.dx, r.res.dy);
    r.res.cost = std::isfinite(at) ? at : costs[best];
    // An optimum on the window's edge may lie beyond it.
    r.res.status = inner_x && inner_y ? AlignStatus::kConverged : AlignStatus::kNotConverged;
}

// Eq. 2.58, v <- w v + alpha g (p_i - x) + beta g (p_g - x), and Eq. 2.59,
// x <- x + v, with Clerc and Kennedy's constriction values for w, alpha,
// beta. One particle starts at the start shift (the thesis: particles may be
// placed where the optimum is expected), the rest uniformly over the
// window; a particle reaching the window's edge stops there. Converged when
// the swarm's best has moved less than the step tolerance in 10 iterations.
void particle_swarm(Run& r) {
    constexpr double kInertia = 0.7298, kCognitive = 1.49618, kSocial = 1.49618;
    constexpr int kSettled = 10;  // iterations
    const int np = std::clamp(r.p.particles, 1, kMaxParticles);
    const double rad = r.p.radius, x0 = r.prob.start_dx, y0 = r.prob.start_dy;
    double x[kMaxParticles], y[kMaxParticles], vx[kMaxParticles] = {}, vy[kMaxParticles] = {};
    double px[kMaxParticles], py[kMaxParticles], pc[kMaxParticles];
    Rng rng{r.p.seed};
    int g = 0;
    for (int i = 0; i < np; ++i) {
        x[i] = i == 0 ? x0 : x0 + rad * (2.0 * rng.uniform() - 1.0);
        y[i] = i == 0 ? y0 : y0 + rad * (2.0 * rng.uniform() - 1.0);
        px[i] = x[i];
        py[i] = y[i];
        pc[i] = cost_at(r, x[i], y[i]);
        if (pc[i] < pc[g]) g = i;
    }
    r.visit(px[g], py[g]);
    r.res.status = AlignStatus::kNotConverged;
    // Where the swarm's best was when it last moved by a step tolerance.
    double anchor_x = px[g], anchor_y = py[g];
    int anchor_it = 0;
    for (int it = 1; it <= r.p.swarm_iterations; ++it) {
        r.res.iterations = it;
        for (int i = 0; i < np; ++i) {
            vx[i] = kInertia * vx[i] + kCognitive * rng.uniform() * (px[i] - x[i]) +
                    kSocial * rng.uniform() * (px[g] - x[i]);
            vy[i] = kInertia * vy[i] + kCognitive * rng.uniform() * (py[i] - y[i]) +
                    kSocial * rng.uniform() * (py[g] - y[i]);
            x[i] = std::clamp(x[i] + vx[i], x0 - rad, x0 + rad);
            y[i] = std::clamp(y[i] + vy[i], y0 - rad, y0 + rad);
            const double c = cost_at(r, x[i], y[i]);
            if (c < pc[i]) {
                pc[i] = c;
                px[i] = x[i];
                py[i] = y[i];
                if (c < pc[g]) g = i;
            }
        }
        r.visit(px[g], py[g]);
        if (std::fabs(px[g] - anchor_x) > r.p.step_tolerance ||
            std::fabs(py[g] - anchor_y) > r.p.step_tolerance) {
            anchor_x = px[g];
            anchor_y = py[g];
            anchor_it = it;
        } else if (it - anchor_it >= kSettled) {
            r.res.status = AlignStatus::kConverged;
            break;
        }
    }
    r.res.dx = px[g];
    r.res.dy = py[g];
    r.res.cost = pc[g];
    if (!std::isfinite(pc[g])) {
        r.res.cost = NAN;
        r.res.status = AlignStatus::kOutOfBounds;
    }
}

}  // namespace suelo::vo::align
