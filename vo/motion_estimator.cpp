#include "vo/motion_estimator.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace suelo::vo {
namespace {

struct Pair {
    double px, py, qx, qy;  // body-frame floor points, metres
};

struct Rigid {
    double c = 1.0, s = 0.0, bx = 0.0, by = 0.0;  // Q = A P + b, A = [c -s; s c]
};

Rigid fit(const Pair* p, const bool* use, int n) {
    double w = 0, mpx = 0, mpy = 0, mqx = 0, mqy = 0;
    for (int i = 0; i < n; ++i) {
        if (!use[i]) continue;
        w += 1;
        mpx += p[i].px;
        mpy += p[i].py;
        mqx += p[i].qx;
        mqy += p[i].qy;
    }
    Rigid r;
    if (w == 0) return r;
    mpx /= w;
    mpy /= w;
    mqx /= w;
    mqy /= w;
    double sxx = 0, sxy = 0, syx = 0, syy = 0;
    for (int i = 0; i < n; ++i) {
        if (!use[i]) continue;
        const double ax = p[i].px - mpx, ay = p[i].py - mpy;
        const double bx = p[i].qx - mqx, by = p[i].qy - mqy;
        sxx += ax * bx;
        sxy += ax * by;
        syx += ay * bx;
        syy += ay * by;
    }
    const double phi = std::atan2(sxy - syx, sxx + syy);
    r.c = std::cos(phi);
    r.s = std::sin(phi);
    r.bx = mqx - (r.c * mpx - r.s * mpy);
    r.by = mqy - (r.s * mpx + r.c * mpy);
    return r;
}

// A P + b - Q: where the fit puts the patch minus where it was found.
void residual_vector(const Rigid& r, const Pair& p, double& ex, double& ey) {
    ex = r.c * p.px - r.s * p.py + r.bx - p.qx;
    ey = r.s * p.px + r.c * p.py + r.by - p.qy;
}

double residual(const Rigid& r, const Pair& p) {
    double ex, ey;
    residual_vector(r, p, ex, ey);
    return std::sqrt(ex * ex + ey * ey);
}

// Solves h x = g (3 x 3, symmetric positive definite) by Cramer's rule.
bool solve3(const double h[3][3], const double g[3], double x[3]) {
    auto det = [](const double m[3][3]) {
        return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
               m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
               m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    };
    const double d = det(h);
    if (!(std::fabs(d) > 1e-300)) return false;
    for (int col = 0; col < 3; ++col) {
        double m[3][3];
        for (int a = 0; a < 3; ++a)
            for (int b = 0; b < 3; ++b)
                m[a][b] = b == col ? g[a] : h[a][b];
        x[col] = det(m) / d;
    }
    return true;
}

// Floor relief: a patch on a bump is closer to the camera, and the flat
// floor model reads its points scaled by H / (H - h). The rotation is the
// same for every patch, the translation is not: q = A p + b (1 + e_i), a
// per-patch stretch along b. What of the residuals lies along b beyond what
// lies across it is that stretch; the fit is done again with the residuals
// along b weighted down by it (Gauss-Newton on phi, b, two steps). On a flat
// floor both shares are alike and the rigid fit stands.
void refit_for_relief(const Pair* p, const bool* use, int n, Rigid& r) {
    const double blen = std::hypot(r.bx, r.by);
    if (blen <= 0) return;
    const double ux = r.bx / blen, uy = r.by / blen;
    double along = 0, across = 0;
    int k = 0;
    for (int i = 0; i < n; ++i) {
        if (!use[i]) continue;
        double ex, ey;
        residual_vector(r, p[i], ex, ey);
        const double a = ex * ux + ey * uy, c = -ex * uy + ey * ux;
        along += a * a;
        across += c * c;
        ++k;
    }
    if (k < 12 || across <= 0 || along < 4.0 * across) return;
    // Weights across 1, along across / along (the stretch's share).
    const double wa = across / along;
    double phi = std::atan2(r.s, r.c);
    for (int step = 0; step < 2; ++step) {
        const double c = std::cos(phi), sn = std::sin(phi);
        const Rigid cur{c, sn, r.bx, r.by};
        double h[3][3] = {}, g[3] = {};
        for (int i = 0; i < n; ++i) {
            if (!use[i]) continue;
            double ex, ey;
            residual_vector(cur, p[i], ex, ey);
            const double jx = -sn * p[i].px - c * p[i].py, jy = c * p[i].px - sn * p[i].py;
            // W = I - (1 - wa) u u^T; J = [j, I]: rows x and y of d e / d(phi, bx, by).
            const double J[2][3] = {{jx, 1, 0}, {jy, 0, 1}};
            const double W[2][2] = {{1 - (1 - wa) * ux * ux, -(1 - wa) * ux * uy},
                                    {-(1 - wa) * ux * uy, 1 - (1 - wa) * uy * uy}};
            const double e[2] = {ex, ey};
            for (int a = 0; a < 3; ++a)
                for (int rr = 0; rr < 2; ++rr)
                    for (int cc = 0; cc < 2; ++cc) {
                        const double w = J[rr][a] * W[rr][cc];
                        g[a] += w * e[cc];
                        for (int b = 0; b < 3; ++b)
                            h[a][b] += w * J[cc][b];
                    }
        }
        double d[3];
        if (!solve3(h, g, d)) return;
        phi -= d[0];
        r.bx -= d[1];
        r.by -= d[2];
    }
    r.c = std::cos(phi);
    r.s = std::sin(phi);
}

// The tracked patches' centres, before and after, on the floor (at most
// kMaxPatches, use[] set for each); returns how many.
int floor_pairs(const Patch* patches, const Track* tracks, int n, int m, const CameraGeometry& cam,
                Pair* pairs, bool* use) {
    const double half = (m - 1) / 2.0;
    int k = 0;
    for (int i = 0; i < n && k < kMaxPatches; ++i) {
        if (tracks[i].status != TrackStatus::kOk) continue;
        const double u = patches[i].x + half, v = patches[i].y + half;
        Pair& pr = pairs[k];
        if (!pixel_to_floor(cam, u, v, pr.px, pr.py) ||
            !pixel_to_floor(cam, u + tracks[i].dx, v + tracks[i].dy, pr.qx, pr.qy))
            continue;
        use[k] = true;
        ++k;
    }
    return k;
}

// Eq. 5.20: t = mean of the shifts; a pure translation moves every floor
// point by -t in the body frame.
void mean_shift(const Pair* pairs, int k, double m_per_px, FrameMotion& out) {
    double sx = 0, sy = 0;
    for (int i = 0; i < k; ++i) {
        sx += pairs[i].px - pairs[i].qx;
        sy += pairs[i].py - pairs[i].qy;
    }
    out.dx = sx / k;
    out.dy = sy / k;
    out.inliers = k;
    double rr = 0;
    for (int i = 0; i < k; ++i) {
        const double ex = pairs[i].px - pairs[i].qx - out.dx,
                     ey = pairs[i].py - pairs[i].qy - out.dy;
        rr += ex * ex + ey * ey;
    }
    out.rms_px = std::sqrt(rr / k) / m_per_px;
    out.valid = true;
}

// The rigid fit with outliers dropped at 3 robust sigmas (MAD, at least
// 0.25 px), refitted up to four rounds until the inliers stay the same.
// False when fewer than 3 remain.
bool fit_rejecting_outliers(const Pair* pairs, bool* use, int k, double m_per_px, Rigid& r) {
    r = fit(pairs, use, k);
    for (int round = 0; round < 4; ++round) {
        std::array<double, kMaxPatches> res, sorted;
        for (int i = 0; i < k; ++i)
            sorted[i] = res[i] = residual(r, pairs[i]);
        std::nth_element(sorted.begin(), sorted.begin() + k / 2, sorted.begin() + k);
        const double mad = sorted[k / 2];
        const double limit = std::max(0.25 * m_per_px, 3.0 * 1.4826 * mad);
        int kept = 0;
        bool changed = false;
        for (int i = 0; i < k; ++i) {
            const bool keep = res[i] <= limit;
            changed |= keep != use[i];
            use[i] = keep;
            kept += keep;
        }
        if (kept < 3) return false;
        r = fit(pairs, use, k);
        if (!changed) break;
    }
    return true;
}

// A patch is aligned to a few hundredths of a pixel at best (README, the
// aligners compared: 0.03-0.04 px median): the residual's floor, so that a
// fit that happens to leave no residual is not taken as exact.
constexpr double kMinPatchSigmaPx = 0.05;

// The information of the motion (tx, ty, theta) from the inliers: each
// gives Q = R(-theta) (P - t) in x and y with the residual variance
// sigma2 per component: sum J^T J / sigma2.
void motion_information(const Pair* pairs, const bool* use, int k, double sigma2,
                        FrameMotion& out) {
    const double c = std::cos(out.dyaw), s = std::sin(out.dyaw);
    double h[3][3] = {};
    for (int i = 0; i < k; ++i) {
        if (!use[i]) continue;
        const double px = pairs[i].px - out.dx, py = pairs[i].py - out.dy;
        // Rows: dQx, dQy by (tx, ty, theta).
        const double J[2][3] = {{-c, -s, -s * px + c * py}, {s, -c, -c * px - s * py}};
        for (int a = 0; a < 3; ++a)
            for (int b = 0; b < 3; ++b)
                h[a][b] += J[0][a] * J[0][b] + J[1][a] * J[1][b];
    }
    for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b)
            out.info[a][b] = h[a][b] / sigma2;
}

// The robot's motion from the fit of the floor points, with its inliers'
// residual and information.
void rigid_motion(const Pair* pairs, const bool* use, int k, const Rigid& r, double m_per_px,
                  FrameMotion& out) {
    double rr = 0;
    int inl = 0;
    for (int i = 0; i < k; ++i) {
        if (!use[i]) continue;
        const double e = residual(r, pairs[i]);
        rr += e * e;
        ++inl;
    }
    // Q = A P + b with A = R(-theta), b = -A t  =>  theta = -phi, t = -A^T b.
    out.dyaw = -std::atan2(r.s, r.c);
    out.dx = -(r.c * r.bx + r.s * r.by);
    out.dy = -(-r.s * r.bx + r.c * r.by);
    out.inliers = inl;
    out.rms_px = std::sqrt(rr / inl) / m_per_px;
    out.valid = true;
    const double floor_m = kMinPatchSigmaPx * m_per_px;
    motion_information(pairs, use, k, std::max(rr / inl / 2.0, floor_m * floor_m), out);
}

}  // namespace

FrameMotion estimate_motion(const Patch* patches, const Track* tracks, int n, int m,
                            const CameraGeometry& cam, MotionModel model) {
    FrameMotion out;
    std::array<Pair, kMaxPatches> pairs;
    std::array<bool, kMaxPatches> use{};
    const int k = floor_pairs(patches, tracks, n, m, cam, pairs.data(), use.data());
    out.tracked = k;
    if (k == 0) return out;
    const double m_per_px = cam.metres_per_pixel();
    if (model == MotionModel::kMean) {
        mean_shift(pairs.data(), k, m_per_px, out);
        return out;
    }
    if (k < 3) return out;
    Rigid r;
    if (!fit_rejecting_outliers(pairs.data(), use.data(), k, m_per_px, r)) return out;
    refit_for_relief(pairs.data(), use.data(), k, r);
    rigid_motion(pairs.data(), use.data(), k, r, m_per_px, out);
    return out;
}

}  // namespace suelo::vo
