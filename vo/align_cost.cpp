#include "vo/align_cost.h"

#include <algorithm>
#include <cmath>

namespace suelo::vo::align {
namespace {

bool inside(const ImageView& img, int x, int y, int w, int h) {
    return x >= 0 && y >= 0 && x + w <= img.width && y + h <= img.height;
}

// The sums over the patch the cost and the normal equations are made of:
// e = I(x + p) - T(x), J the residual's Jacobian.
struct Sums {
    double e = 0, ee = 0;
    double jx = 0, jy = 0, jxe = 0, jye = 0, jxx = 0, jxy = 0, jyy = 0;
};

// Bilinear weights of the fractional part of the shift, and the rows
// around one patch row of the frame (-1 .. +2, for the gradients).
struct Sampler {
    double w00, w10, w01, w11;
    const uint8_t *rm, *r0, *r1, *r2;
    double value(int c) const {
        return w00 * r0[c] + w10 * r0[c + 1] + w01 * r1[c] + w11 * r1[c + 1];
    }
    // The frame's central-difference gradient (/2), sampled bilinearly.
    double grad_x(int c) const {
        return 0.5 * (w00 * (r0[c + 1] - r0[c - 1]) + w10 * (r0[c + 2] - r0[c]) +
                      w01 * (r1[c + 1] - r1[c - 1]) + w11 * (r1[c + 2] - r1[c]));
    }
    double grad_y(int c) const {
        return 0.5 * (w00 * (r1[c] - rm[c]) + w10 * (r1[c + 1] - rm[c + 1]) +
                      w01 * (r2[c] - r0[c]) + w11 * (r2[c + 1] - r0[c + 1]));
    }
};

void add_row(const AlignScratch& s, const Sampler& sm, int row, Jacobian j, Sums& u) {
    const int m = s.m;
    const float* t = s.t + row * m;
    for (int c = 0; c < m; ++c) {
        const double e = sm.value(c) - t[c];
        u.e += e;
        u.ee += e * e;
        if (j == Jacobian::kNone) continue;
        if (j == Jacobian::kTemplate) {
            // The Hessian's sums are the template's, made once.
            u.jxe += s.gx[row * m + c] * e;
            u.jye += s.gy[row * m + c] * e;
            continue;
        }
        const double gx = sm.grad_x(c), gy = sm.grad_y(c);
        u.jx += gx;
        u.jy += gy;
        u.jxe += gx * e;
        u.jye += gy * e;
        u.jxx += gx * gx;
        u.jxy += gx * gy;
        u.jyy += gy * gy;
    }
}

}  // namespace

bool prepare_template(const ImageView& prev, int x, int y, int m, int brightness, AlignScratch& s) {
    if (m < 2 || m > kMaxAlignPatch || !inside(prev, x - 1, y - 1, m + 2, m + 2)) return false;
    s.m = m;
    s.sum_gx = s.sum_gy = s.sum_gxx = s.sum_gxy = s.sum_gyy = 0;
    for (int r = 0; r < m; ++r) {
        const uint8_t* p = prev.row(y + r) + x;
        for (int c = 0; c < m; ++c) {
            const int i = r * m + c;
            s.t[i] = static_cast<float>(std::clamp(p[c] + brightness, 0, 255));
            // The gradients of the picture itself: a clipped brightness
            // shift flattens the values, not the texture's slope.
            s.gx[i] = 0.5f * static_cast<float>(p[c + 1] - p[c - 1]);
            s.gy[i] = 0.5f * static_cast<float>(p[c + prev.stride] - p[c - prev.stride]);
            s.sum_gx += s.gx[i];
            s.sum_gy += s.gy[i];
            s.sum_gxx += static_cast<double>(s.gx[i]) * s.gx[i];
            s.sum_gxy += static_cast<double>(s.gx[i]) * s.gy[i];
            s.sum_gyy += static_cast<double>(s.gy[i]) * s.gy[i];
        }
    }
    return true;
}

bool evaluate(const AlignScratch& s, const ImageView& cur, int x, int y, double dx, double dy,
              AlignCost cost, Jacobian j, Normal& out) {
    const int m = s.m;
    if (!(std::fabs(dx) < 1e6 && std::fabs(dy) < 1e6)) return false;  // also NaN
    const double fdx = std::floor(dx), fdy = std::floor(dy);
    const int ix = x + static_cast<int>(fdx), iy = y + static_cast<int>(fdy);
    if (!inside(cur, ix - 1, iy - 1, m + 3, m + 3)) return false;
    const double fx = dx - fdx, fy = dy - fdy;
    Sampler sm{(1 - fx) * (1 - fy),
               fx * (1 - fy),
               (1 - fx) * fy,
               fx * fy,
               nullptr,
               nullptr,
               nullptr,
               nullptr};
    Sums u;
    for (int r = 0; r < m; ++r) {
        sm.rm = cur.row(iy + r - 1) + ix;
        sm.r0 = cur.row(iy + r) + ix;
        sm.r1 = cur.row(iy + r + 1) + ix;
        sm.r2 = cur.row(iy + r + 2) + ix;
        add_row(s, sm, r, j, u);
    }
    if (j == Jacobian::kTemplate) {
        u.jx = s.sum_gx;
        u.jy = s.sum_gy;
        u.jxx = s.sum_gxx;
        u.jxy = s.sum_gxy;
        u.jyy = s.sum_gyy;
    }
    // Zero mean: r = e - mean e, J - mean J; sum (J - mJ)(e - me) = sum J e - sum J sum e / n.
    const double n = static_cast<double>(m) * m;
    const double k = cost == AlignCost::kZeroMean ? 1.0 / n : 0.0;
    out.cost = (u.ee - k * u.e * u.e) / n;
    out.bx = u.jxe - k * u.jx * u.e;
    out.by = u.jye - k * u.jy * u.e;
    out.hxx = u.jxx - k * u.jx * u.jx;
    out.hxy = u.jxy - k * u.jx * u.jy;
    out.hyy = u.jyy - k * u.jy * u.jy;
    return true;
}

bool well_conditioned(const Normal& nrm, int n, double min_eigen) {
    const double tr = nrm.hxx + nrm.hyy;
    const double det = nrm.hxx * nrm.hyy - nrm.hxy * nrm.hxy;
    const double lmin = 0.5 * (tr - std::sqrt(std::max(0.0, tr * tr - 4 * det)));
    return lmin >= min_eigen * n && det > 0;  // false for NaN too
}

bool newton_step(const Normal& nrm, int n, double min_eigen, double& sx, double& sy) {
    if (!well_conditioned(nrm, n, min_eigen)) return false;
    const double det = nrm.hxx * nrm.hyy - nrm.hxy * nrm.hxy;
    sx = -(nrm.hyy * nrm.bx - nrm.hxy * nrm.by) / det;
    sy = -(nrm.hxx * nrm.by - nrm.hxy * nrm.bx) / det;
    return true;
}

bool Run::in_window(double dx, double dy) const {
    return std::fabs(dx - prob.start_dx) <= p.radius && std::fabs(dy - prob.start_dy) <= p.radius;
}

}  // namespace suelo::vo::align
