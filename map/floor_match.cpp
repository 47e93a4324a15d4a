#include "map/floor_match.h"

#include <algorithm>
#include <cmath>

namespace suelo::map {

const char* match_status_name(MatchStatus s) {
    switch (s) {
        case MatchStatus::kOk:
            return "ok";
        case MatchStatus::kNoOverlap:
            return "no overlap";
        case MatchStatus::kAmbiguous:
            return "ambiguous";
        case MatchStatus::kLowScore:
            return "low score";
        case MatchStatus::kNoConvergence:
            return "no convergence";
    }
    return "?";
}

namespace {

constexpr int kMaxSearch = 24;
constexpr int kCoarseStride = 3;

// Running sums of a ZNCC: n, sum k, sum c, sum k^2, sum c^2, sum k c.
struct Sums {
    double n = 0, k = 0, c = 0, kk = 0, cc = 0, kc = 0;
    void add(double kv, double cv) {
        n += 1;
        k += kv;
        c += cv;
        kk += kv * kv;
        cc += cv * cv;
        kc += kv * cv;
    }
    double zncc() const {
        if (n < 16) return -1.0;
        const double vk = kk - k * k / n, vc = cc - c * c / n;
        if (vk <= 1e-9 || vc <= 1e-9) return -1.0;
        return (kc - k * c / n) / std::sqrt(vk * vc);
    }
};

// Where cell (c, r) of the current image falls in the keyframe at T: an
// affine map of the cell coordinates (the grid is affine, T rigid), so
// built once per T from three cells.
struct CellWarp {
    double k0c = 0, k0r = 0, dcc = 0, dcr = 0, drc = 0, drr = 0;
    CellWarp(const FloorGrid& g, const Se2& t) {
        const double cs = std::cos(t.yaw), sn = std::sin(t.yaw);
        auto at = [&](double c, double r, double& kc, double& kr) {
            double X, Y;
            g.to_floor(c, r, X, Y);
            g.to_cell(cs * X - sn * Y + t.x, sn * X + cs * Y + t.y, kc, kr);
        };
        double c1, r1, c2, r2;
        at(0, 0, k0c, k0r);
        at(1, 0, c1, r1);
        at(0, 1, c2, r2);
        dcc = c1 - k0c, dcr = r1 - k0r;  // per current column
        drc = c2 - k0c, drr = r2 - k0r;  // per current row
    }
    void operator()(double c, double r, double& kc, double& kr) const {
        kc = k0c + c * dcc + r * drc;
        kr = k0r + c * dcr + r * drr;
    }
};

// Bilinear value and gradient (per cell) of img at (x, y); false outside
// or next to a masked cell.
bool bilinear(const FloorImage& img, int n, double x, double y, double& v, double& gx, double& gy) {
    const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
    if (x0 < 0 || y0 < 0 || x0 + 1 >= n || y0 + 1 >= n) return false;
    const double fx = x - x0, fy = y - y0;
    const uint8_t* p = img.pixels.data() + y0 * n + x0;
    if (p[0] == kMaskedCell || p[1] == kMaskedCell || p[n] == kMaskedCell ||
        p[n + 1] == kMaskedCell)
        return false;
    const double a = p[0], b = p[1], c = p[n], d = p[n + 1];
    v = (1 - fy) * ((1 - fx) * a + fx * b) + fy * ((1 - fx) * c + fx * d);
    gx = (1 - fy) * (b - a) + fy * (d - c);
    gy = (1 - fx) * (c - a) + fx * (d - b);
    return true;
}

// Whether score (r, c) of a side x side grid is no lower than any of its
// neighbours inside the grid.
bool local_maximum(const double* score, int side, int r, int c) {
    const double v = score[r * side + c];
    for (int dr = -1; dr <= 1; ++dr)
        for (int dc = -1; dc <= 1; ++dc) {
            const int rr = r + dr, cc = c + dc;
            if ((dr || dc) && rr >= 0 && cc >= 0 && rr < side && cc < side &&
                score[rr * side + cc] > v)
                return false;
        }
    return true;
}

// A keyframe cell shift (dc, dr) as a change of T's translation.
Se2 shifted(const FloorGrid& g, Se2 t, int dc, int dr) {
    t.x -= dr * g.resolution_m;
    t.y -= dc * g.resolution_m;
    return t;
}

// One Gauss-Newton step on (yaw, x, y); false when singular. step: the update.
bool gauss_newton_step(const FloorGrid& g, const FloorImage& key, const FloorImage& cur,
                       const Se2& t, double step[3]) {
    const CellWarp warp(g, t);
    const int n = g.cells;
    // Means and spreads of both sides over the overlap, held for the step.
    Sums s;
    for (int r = 0; r < n; r += 2)
        for (int c = 0; c < n; c += 2) {
            double kc, kr, v, gx, gy;
            warp(c, r, kc, kr);
            const uint8_t cv = cur.pixels[r * n + c];
            if (cv != kMaskedCell && bilinear(key, n, kc, kr, v, gx, gy)) s.add(v, cv);
        }
    if (s.n < 64) return false;
    const double mk = s.k / s.n, mc = s.c / s.n;
    const double sk = std::sqrt(std::max(1e-6, s.kk / s.n - mk * mk));
    const double sc = std::sqrt(std::max(1e-6, s.cc / s.n - mc * mc));
    const double cs = std::cos(t.yaw), sn = std::sin(t.yaw), inv_res = 1.0 / g.resolution_m;
    double H[6] = {0, 0, 0, 0, 0, 0}, b[3] = {0, 0, 0};
    for (int r = 0; r < n; r += 2)
        for (int c = 0; c < n; c += 2) {
            double X, Y, kc, kr, v, gx, gy;
            warp(c, r, kc, kr);
            if (cur.pixels[r * n + c] == kMaskedCell || !bilinear(key, n, kc, kr, v, gx, gy))
                continue;
            g.to_floor(c, r, X, Y);
            // dK/dX = -gy / res (rows run backwards in X), dK/dY = -gx / res.
            const double kx = -gy * inv_res / sk, ky = -gx * inv_res / sk;
            const double j[3] = {kx * (-sn * X - cs * Y) + ky * (cs * X - sn * Y), kx, ky};
            const double e = (v - mk) / sk - (cur.pixels[r * n + c] - mc) / sc;
            H[0] += j[0] * j[0], H[1] += j[0] * j[1], H[2] += j[0] * j[2];
            H[3] += j[1] * j[1], H[4] += j[1] * j[2], H[5] += j[2] * j[2];
            for (int i = 0; i < 3; ++i)
                b[i] -= j[i] * e;
        }
    // The 3x3 symmetric solve (Cramer's rule).
    const double a00 = H[0], a01 = H[1], a02 = H[2], a11 = H[3], a12 = H[4], a22 = H[5];
    const double c00 = a11 * a22 - a12 * a12, c01 = a02 * a12 - a01 * a22,
                 c02 = a01 * a12 - a02 * a11;
    const double det = a00 * c00 + a01 * c01 + a02 * c02;
    if (!(std::fabs(det) > 1e-30)) return false;
    const double c11 = a00 * a22 - a02 * a02, c12 = a01 * a02 - a00 * a12,
                 c22 = a00 * a11 - a01 * a01;
    step[0] = (c00 * b[0] + c01 * b[1] + c02 * b[2]) / det;
    step[1] = (c01 * b[0] + c11 * b[1] + c12 * b[2]) / det;
    step[2] = (c02 * b[0] + c12 * b[1] + c22 * b[2]) / det;
    return true;
}

}  // namespace

double zncc_at(const FloorGrid& g, const FloorImage& key, const FloorImage& cur, const Se2& t,
               double* overlap) {
    const CellWarp warp(g, t);
    const int n = g.cells;
    Sums s;
    double valid = 0;  // the current image's cells not masked
    for (int r = 0; r < n; ++r)
        for (int c = 0; c < n; ++c) {
            double kc, kr, v, gx, gy;
            const uint8_t cv = cur.pixels[r * n + c];
            if (cv == kMaskedCell) continue;
            valid += 1;
            warp(c, r, kc, kr);
            if (bilinear(key, n, kc, kr, v, gx, gy)) s.add(v, cv);
        }
    if (overlap) *overlap = valid > 0 ? s.n / valid : 0;
    return s.zncc();
}

FloorMatcher::FloorMatcher(const FloorGrid& grid, const MatchParams& p)
    : grid_(grid), p_(p), radius_(std::clamp(p.search_cells, 1, kMaxSearch)) {
    yaws_ = 1 + 2 * static_cast<int>(std::floor(p.yaw_span_deg / p.yaw_step_deg + 1e-9));
    const int side = 2 * radius_ + 1;
    scores_.assign(static_cast<size_t>(yaws_) * side * side, -2.0);
    const int per_side = (grid.cells - 2 + kCoarseStride - 1) / kCoarseStride;
    samples_.assign(3 * static_cast<size_t>(per_side) * per_side, 0);
}

// One yaw's ZNCC at every integer cell shift of the keyframe, into score.
void FloorMatcher::coarse_yaw(const FloorImage& key, const FloorImage& cur, const Se2& t,
                              int radius, double* score) {
    const CellWarp warp(grid_, t);
    const int n = grid_.cells;
    int m = 0;
    for (int r = 1; r < n - 1; r += kCoarseStride)
        for (int c = 1; c < n - 1; c += kCoarseStride) {
            double kc, kr;
            if (cur.pixels[r * n + c] == kMaskedCell) continue;
            warp(c, r, kc, kr);
            samples_[3 * m] = static_cast<int>(std::lround(kc));
            samples_[3 * m + 1] = static_cast<int>(std::lround(kr));
            samples_[3 * m + 2] = cur.pixels[r * n + c];
            ++m;
        }
    const int side = 2 * radius + 1;
    for (int dr = -radius; dr <= radius; ++dr)
        for (int dc = -radius; dc <= radius; ++dc) {
            Sums s;
            for (int i = 0; i < m; ++i) {
                const int x = samples_[3 * i] + dc, y = samples_[3 * i + 1] + dr;
                if (x < 0 || y < 0 || x >= n || y >= n) continue;
                const uint8_t kv = key.pixels[y * n + x];
                if (kv != kMaskedCell) s.add(kv, samples_[3 * i + 2]);
            }
            score[(dr + radius) * side + dc + radius] = s.zncc();
        }
}

// The best local maximum of the scores 3+ cells from the peak (bdr, bdc).
FloorMatcher::Peak FloorMatcher::second_peak(int yaws, int radius, const Peak& best) const {
    const int side = 2 * radius + 1;
    Peak second;
    for (int y = 0; y < yaws; ++y) {
        const double* sc = &scores_[static_cast<size_t>(y) * side * side];
        for (int i = 0; i < side * side; ++i) {
            const int r = i / side, c = i % side;
            if (std::max(std::abs(r - radius - best.dr), std::abs(c - radius - best.dc)) < 3)
                continue;
            if (sc[i] > second.score && local_maximum(sc, side, r, c))
                second = Peak{sc[i], y, r - radius, c - radius};
        }
    }
    return second;
}

// Gauss-Newton from t; the ZNCC where it ends (t updated), -2 when it fails
// or leaves the overlap.
double FloorMatcher::polish(const FloorImage& key, const FloorImage& cur, Se2& t, int& iterations) {
    for (iterations = 0; iterations < p_.iterations; ++iterations) {
        double d[3];
        if (!gauss_newton_step(grid_, key, cur, t, d)) return -2;
        t.yaw += d[0], t.x += d[1], t.y += d[2];
        if (std::fabs(d[0]) < 1e-6 && std::hypot(d[1], d[2]) < 1e-6) break;
    }
    double overlap = 0;
    const double z = zncc_at(grid_, key, cur, t, &overlap);
    return overlap < p_.min_overlap ? -2 : z;
}

// The refined score of the second peak, or its coarse one when refining
// slides it into the first (then it was the first peak's slope).
double FloorMatcher::refined_second(const FloorImage& key, const FloorImage& cur, Se2& t,
                                    const Se2& first, double coarse) {
    int iterations = 0;
    const Se2 start = t;
    const double z = polish(key, cur, t, iterations);
    const double apart = std::hypot(t.x - first.x, t.y - first.y) / grid_.resolution_m;
    if (apart >= 1.5) return std::max(z, coarse);
    t = start;
    return coarse;
}

double FloorMatcher::self_similarity(const FloorImage& img) {
    coarse_yaw(img, img, Se2{}, radius_, scores_.data());
    const Peak second = second_peak(1, radius_, Peak{1.0, 0, 0, 0});
    if (second.score <= -1) return second.score;
    Se2 t = shifted(grid_, Se2{}, second.dc, second.dr);
    return refined_second(img, img, t, Se2{}, second.score);
}

MatchResult FloorMatcher::match(const FloorImage& key, const FloorImage& cur, const Se2& predicted,
                                int search_cells) {
    MatchResult res;
    const int radius = search_cells > 0 ? std::min(search_cells, radius_) : radius_;
    const int side = 2 * radius + 1, half = yaws_ / 2;
    const size_t count = static_cast<size_t>(yaws_) * side * side;
    const double step = p_.yaw_step_deg * M_PI / 180;
    for (int y = 0; y < yaws_; ++y)
        coarse_yaw(key, cur, Se2{predicted.x, predicted.y, predicted.yaw + (y - half) * step},
                   radius, &scores_[static_cast<size_t>(y) * side * side]);
    const size_t b = std::max_element(scores_.begin(), scores_.begin() + static_cast<long>(count)) -
                     scores_.begin();
    const int bi = static_cast<int>(b) % (side * side);
    const Peak best{scores_[b], static_cast<int>(b) / (side * side), bi / side - radius,
                    bi % side - radius};
    res.coarse_zncc = best.score;
    if (best.score <= -1) return res;  // kNoOverlap
    auto at = [&](const Peak& pk) {
        return shifted(grid_, Se2{predicted.x, predicted.y, predicted.yaw + (pk.yaw - half) * step},
                       pk.dc, pk.dr);
    };
    Se2 t = at(best);
    res.zncc = polish(key, cur, t, res.iterations);
    res.key_from_current = t;
    if (res.zncc <= -1) {
        res.status = MatchStatus::kNoConvergence;
        return res;
    }
    // The best other peak (a local maximum 3+ cells away), refined: a
    // smooth floor's single peak is broad, a repeating floor's second peak
    // scores as high as the first.
    const Peak second = second_peak(yaws_, radius, best);
    double z2 = -1;
    if (second.score > -1) {
        Se2 t2 = at(second);
        z2 = refined_second(key, cur, t2, t, second.score);
        res.second_offset_m = std::hypot(t2.x - predicted.x, t2.y - predicted.y);
    }
    res.distinctness = (1 - z2) / std::max(1e-3, 1 - res.zncc);
    res.offset_m = std::hypot(t.x - predicted.x, t.y - predicted.y);
    if (res.offset_m > (radius + 2) * grid_.resolution_m)
        res.status = MatchStatus::kNoConvergence;
    else if (res.distinctness < p_.min_distinctness)
        res.status = MatchStatus::kAmbiguous;
    else
        res.status = res.zncc >= p_.min_zncc ? MatchStatus::kOk : MatchStatus::kLowScore;
    return res;
}

}  // namespace suelo::map
