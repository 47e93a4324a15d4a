#include "vo/patch_tracker.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "vo/kernels.h"

namespace suelo::vo {
namespace {

constexpr int kMaxPatch = 64;
constexpr int kMaxRadius = 16;

int round_div2(int v) {
    return v >= 0 ? (v + 1) / 2 : -((-v + 1) / 2);
}

bool inside(const ImageView& img, int x, int y, int w, int h) {
    return x >= 0 && y >= 0 && x + w <= img.width && y + h <= img.height;
}

}  // namespace

bool make_lk_template(const ImageView& prev, int x0, int y0, int m, int16_t* gx, int16_t* gy,
                      LkTemplate& t) {
    if (m > kMaxPatch || !inside(prev, x0 - 1, y0 - 1, m + 2, m + 2)) return false;
    // Template gradients (central differences, x2) and the constant
    // Gauss-Newton Hessian of the inverse-compositional formulation.
    lk_gradients(prev.row(y0) + x0, prev.stride, m, gx, gy, t.sums);
    t.gx = gx;
    t.gy = gy;
    return true;
}

namespace {

// The template's pixels as the current frame should see them: shifted by
// the brightness step when there is one (into `buf`, m x m).
struct TemplatePixels {
    const uint8_t* px;
    int stride;
};

TemplatePixels shifted_template(const ImageView& img, int x, int y, int w, int brightness,
                                uint8_t* buf) {
    if (brightness == 0) return TemplatePixels{img.row(y) + x, img.stride};
    add_offset(img.row(y) + x, img.stride, w, w, brightness, buf);
    return TemplatePixels{buf, w};
}

Track refine(const ImageView& prev, const ImageView& cur, int x0, int y0, int m, int start_dx,
             int start_dy, int iterations, const LkTemplate* tmpl, TemplatePixels tp);

}  // namespace

Track refine_lk(const ImageView& prev, const ImageView& cur, int x0, int y0, int m, int start_dx,
                int start_dy, int iterations, const LkTemplate* tmpl, int brightness) {
    if (m > kMaxPatch || !inside(prev, x0 - 1, y0 - 1, m + 2, m + 2)) {
        Track t;
        t.dx = start_dx;
        t.dy = start_dy;
        return t;
    }
    uint8_t buf[kMaxPatch * kMaxPatch];
    return refine(prev, cur, x0, y0, m, start_dx, start_dy, iterations, tmpl,
                  shifted_template(prev, x0, y0, m, brightness, buf));
}

namespace {

// The template's normal equations (gradients x2) and the sums the mean
// normalization needs.
struct LkSystem {
    double hxx, hxy, hyy, sgx, sgy;  // H and the gradient sums
    double sum_t;                    // the template's pixel sum
    double det, n;                   // det H, pixels
};

// One inverse-compositional step in Q8 from lk_patch()'s sums `acc`; false
// when it is not finite or over two pixels (diverging). residual: the mean
// absolute error, grey levels.
bool lk_step(const LkSystem& h, const int64_t acc[4], int& sx, int& sy, double& residual) {
    const double bx = static_cast<double>(acc[0]), by = static_cast<double>(acc[1]);
    // Mean normalization: remove the brightness offset between the patches,
    // sum(g * (e - mean_e)) = sum(g * e) - mean_e * sum(g).
    const double mean_e = (static_cast<double>(acc[2]) - 256.0 * h.sum_t) / h.n;
    const double bxn = bx - mean_e * h.sgx;
    const double byn = by - mean_e * h.sgy;
    residual = static_cast<double>(acc[3]) / (256.0 * h.n);
    // Gradients are x2 and errors x256: the step in Q8 is 2 * H^-1 b.
    const double step_x = 2.0 * (h.hyy * bxn - h.hxy * byn) / h.det;
    const double step_y = 2.0 * (h.hxx * byn - h.hxy * bxn) / h.det;
    if (!std::isfinite(step_x) || !std::isfinite(step_y) || std::fabs(step_x) > 512.0 ||
        std::fabs(step_y) > 512.0)
        return false;
    sx = static_cast<int>(std::lround(step_x));
    sy = static_cast<int>(std::lround(step_y));
    return true;
}

// The normal equations of template `tmpl` against pixels `tp`; false when
// H is degenerate (an edge or a flat patch).
bool lk_system(const ImageView& prev, int x0, int y0, int m, const LkTemplate& tmpl,
               TemplatePixels tp, LkSystem& h) {
    const int64_t hxx = tmpl.sums[0], hxy = tmpl.sums[1], hyy = tmpl.sums[2];
    // A shifted template's own sum (saturation can clip the shift).
    const bool own_pixels = tp.px == prev.row(y0) + x0;
    h.sum_t = static_cast<double>(own_pixels ? tmpl.sums[5] : block_sum(tp.px, tp.stride, m, m));
    h.hxx = static_cast<double>(hxx);
    h.hxy = static_cast<double>(hxy);
    h.hyy = static_cast<double>(hyy);
    h.sgx = static_cast<double>(tmpl.sums[3]);
    h.sgy = static_cast<double>(tmpl.sums[4]);
    h.det = h.hxx * h.hyy - h.hxy * h.hxy;
    h.n = static_cast<double>(m) * m;
    const double trace = static_cast<double>(hxx + hyy);
    return !(h.det <= 1e-9 * trace * trace || hxx == 0);
}

Track refine(const ImageView& prev, const ImageView& cur, int x0, int y0, int m, int start_dx,
             int start_dy, int iterations, const LkTemplate* tmpl, TemplatePixels tp) {
    Track t;
    t.dx = start_dx;
    t.dy = start_dy;
    if (m > kMaxPatch || !inside(prev, x0 - 1, y0 - 1, m + 2, m + 2)) return t;
    int16_t own_gx[kMaxPatch * kMaxPatch], own_gy[kMaxPatch * kMaxPatch];  // unused when given
    LkTemplate own;
    if (!tmpl) {
        make_lk_template(prev, x0, y0, m, own_gx, own_gy, own);
        tmpl = &own;
    }
    LkSystem h;
    if (!lk_system(prev, x0, y0, m, *tmpl, tp, h)) {
        t.status = TrackStatus::kDegenerate;
        return t;
    }
    // Position in Q8 (1/256 px).
    int u = start_dx * 256, v = start_dy * 256;
    int last_step = 1 << 20;
    double residual = 0.0;
    int done = 0;
    for (int it = 0; it < iterations; ++it) {
        ++done;
        const int ix = u >> 8, iy = v >> 8;  // floor, also for negative shifts
        if (!inside(cur, x0 + ix, y0 + iy, m + 1, m + 1)) {
            t.status = TrackStatus::kOutOfBounds;
            return t;
        }
        int64_t acc[4];
        lk_patch(cur.row(y0 + iy) + x0 + ix, cur.stride, tp.px, tp.stride, tmpl->gx, tmpl->gy, m,
                 u & 255, v & 255, acc);
        int sx = 0, sy = 0;
        if (!lk_step(h, acc, sx, sy, residual)) break;
        u -= sx;
        v -= sy;
        last_step = std::max(std::abs(sx), std::abs(sy));
        if (last_step <= 2) break;  // settled to 2/256 px
    }
    // Noise can leave the last steps dithering by a few 1/256 px; that is
    // converged for our purpose (under 0.02 px).
    t.dx = u / 256.0;
    t.dy = v / 256.0;
    t.residual = residual;
    t.iterations = done;
    t.status = last_step <= 4 ? TrackStatus::kOk : TrackStatus::kNoConvergence;
    return t;
}

// The m x m block at (fx, fy) of `found`, searched +/-2 around (ox, oy) of
// `origin`: true when its best match is within one pixel of (ox, oy).
// brightness: grey levels to add to `found` to match `origin`.
bool comes_back(const ImageView& found, int fx, int fy, const ImageView& origin, int ox, int oy,
                int m, int brightness) {
    if (!inside(found, fx, fy, m, m) || !inside(origin, ox - 2, oy - 2, m + 4, m + 4)) return false;
    uint8_t buf[kMaxPatch * kMaxPatch];
    const TemplatePixels tp = shifted_template(found, fx, fy, m, brightness, buf);
    uint32_t costs[25];
    sad_window(tp.px, tp.stride, origin.row(oy) + ox, origin.stride, m, m, 2, costs);
    int best = 0;
    for (int i = 1; i < 25; ++i)
        if (costs[i] < costs[best]) best = i;
    return std::abs(best % 5 - 2) <= 1 && std::abs(best / 5 - 2) <= 1;
}

}  // namespace

bool check_backward(const ImageView& prev, const ImageView& cur, const Patch& patch, int m,
                    const Track& t) {
    const int bx = patch.x + static_cast<int>(std::lround(t.dx));
    const int by = patch.y + static_cast<int>(std::lround(t.dy));
    return comes_back(cur, bx, by, prev, patch.x, patch.y, m, -t.brightness);
}

bool check_backward_half(const Pyramid& prev, const Pyramid& cur, const Patch& patch, int m,
                         const Track& t) {
    const int bx = static_cast<int>(std::lround((patch.x + t.dx) / 2.0));
    const int by = static_cast<int>(std::lround((patch.y + t.dy) / 2.0));
    return comes_back(cur.level1, bx, by, prev.level1, patch.x / 2, patch.y / 2, m / 2,
                      -t.brightness);
}

namespace {

// Steps 1-2; tp0 is the full-resolution template as step 3 compares it
// (shifted into buf0 when there is a brightness step).
bool search(const Pyramid& prev, const Pyramid& cur, const Patch& patch, double pred_dx,
            double pred_dy, const TrackerParams& p, int brightness, uint8_t* buf0,
            TemplatePixels& tp0, IntegerMatch& match, TrackStatus& status) {
    status = TrackStatus::kOutOfBounds;
    const int m = p.patch, m1 = m / 2;
    const int r1 = p.coarse_radius < kMaxRadius ? p.coarse_radius : kMaxRadius;
    // Step 1: half resolution, around the prediction.
    const int pdx = static_cast<int>(std::lround(pred_dx)),
              pdy = static_cast<int>(std::lround(pred_dy));
    const int tx1 = patch.x / 2, ty1 = patch.y / 2;
    const int cx1 = tx1 + round_div2(pdx), cy1 = ty1 + round_div2(pdy);
    if (!inside(prev.level1, tx1, ty1, m1, m1) ||
        !inside(cur.level1, cx1 - r1, cy1 - r1, m1 + 2 * r1, m1 + 2 * r1))
        return false;
    // The template shifted by the brightness step, then plain SAD: zero-mean
    // SAD with the means of the caller's (a light step, auto-exposure).
    uint8_t buf1[(kMaxPatch / 2) * (kMaxPatch / 2)];
    const TemplatePixels tp1 = shifted_template(prev.level1, tx1, ty1, m1, brightness, buf1);
    uint32_t costs[(2 * kMaxRadius + 1) * (2 * kMaxRadius + 1)];
    const int side = 2 * r1 + 1;
    sad_window(tp1.px, tp1.stride, cur.level1.row(cy1) + cx1, cur.level1.stride, m1, m1, r1, costs);
    int best = 0;
    for (int i = 1; i < side * side; ++i)
        if (costs[i] < costs[best]) best = i;
    const int bx = best % side, by = best / side;
    match.at_edge = bx == 0 || by == 0 || bx == side - 1 || by == side - 1;
    uint32_t second = UINT32_MAX;
    for (int i = 0; i < side * side; ++i) {
        if (std::abs(i % side - bx) <= 1 && std::abs(i / side - by) <= 1) continue;
        if (costs[i] < second) second = costs[i];
    }
    if (second != UINT32_MAX && static_cast<double>(costs[best]) > p.uniqueness * second) {
        status = TrackStatus::kAmbiguous;
        return false;
    }
    // Step 2: full resolution, +/- 1 around the coarse optimum.
    const int dx0 = 2 * (cx1 - tx1 + bx - r1), dy0 = 2 * (cy1 - ty1 + by - r1);
    const int cx = patch.x + dx0, cy = patch.y + dy0;
    if (!inside(cur.level0, cx - 1, cy - 1, m + 2, m + 2)) return false;
    uint32_t fine[9];
    tp0 = shifted_template(prev.level0, patch.x, patch.y, m, brightness, buf0);
    sad_window(tp0.px, tp0.stride, cur.level0.row(cy) + cx, cur.level0.stride, m, m, 1, fine);
    int fb = 0;
    for (int i = 1; i < 9; ++i)
        if (fine[i] < fine[fb]) fb = i;
    match.dx = dx0 + fb % 3 - 1;
    match.dy = dy0 + fb / 3 - 1;
    match.sad = fine[fb];
    status = TrackStatus::kOk;
    return true;
}

}  // namespace

bool search_integer(const Pyramid& prev, const Pyramid& cur, const Patch& patch, double pred_dx,
                    double pred_dy, const TrackerParams& p, int brightness, IntegerMatch& match,
                    TrackStatus& status) {
    uint8_t buf0[kMaxPatch * kMaxPatch];
    TemplatePixels tp0{nullptr, 0};
    return search(prev, cur, patch, pred_dx, pred_dy, p, brightness, buf0, tp0, match, status);
}

void check_refined(Track& t, const IntegerMatch& match, const TrackerParams& p, int brightness) {
    t.brightness = brightness;
    t.best_sad = match.sad;
    t.coarse_at_edge = match.at_edge;
    if (t.status == TrackStatus::kOk) {
        if (std::fabs(t.dx - match.dx) > 1.5 || std::fabs(t.dy - match.dy) > 1.5)
            t.status = TrackStatus::kNoConvergence;
        else if (t.residual > p.max_residual)
            t.status = TrackStatus::kBadResidual;
    }
}

Track track_patch(const Pyramid& prev, const Pyramid& cur, const Patch& patch, double pred_dx,
                  double pred_dy, const TrackerParams& p, const LkTemplate* tmpl, int brightness) {
    Track out;
    out.brightness = brightness;
    IntegerMatch match;
    uint8_t buf0[kMaxPatch * kMaxPatch];
    TemplatePixels tp0{nullptr, 0};
    if (!search(prev, cur, patch, pred_dx, pred_dy, p, brightness, buf0, tp0, match, out.status))
        return out;
    // Step 3: sub-pixel.
    out = refine(prev.level0, cur.level0, patch.x, patch.y, p.patch, match.dx, match.dy,
                 p.lk_iterations, tmpl, tp0);
    check_refined(out, match, p, brightness);
    return out;
}

}  // namespace suelo::vo
