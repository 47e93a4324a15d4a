#include "vo/estimate_fusion.h"

#include <cmath>

namespace suelo::vo {
namespace {

double det3(const double m[3][3]) {
    return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
           m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
           m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
}

// One Jacobi rotation zeroing a[p][q] (a symmetric), accumulated into v.
void jacobi_rotate(double a[3][3], double v[3][3], int p, int q) {
    if (std::fabs(a[p][q]) <= 1e-300) return;
    const double theta = (a[q][q] - a[p][p]) / (2 * a[p][q]);
    const double t = (theta >= 0 ? 1.0 : -1.0) / (std::fabs(theta) + std::sqrt(theta * theta + 1));
    const double c = 1 / std::sqrt(t * t + 1), s = t * c;
    for (int k = 0; k < 3; ++k) {  // columns p, q of a and v
        const double akp = a[k][p], akq = a[k][q];
        a[k][p] = c * akp - s * akq;
        a[k][q] = s * akp + c * akq;
        const double vkp = v[k][p], vkq = v[k][q];
        v[k][p] = c * vkp - s * vkq;
        v[k][q] = s * vkp + c * vkq;
    }
    for (int k = 0; k < 3; ++k) {  // rows p, q of a
        const double apk = a[p][k], aqk = a[q][k];
        a[p][k] = c * apk - s * aqk;
        a[q][k] = s * apk + c * aqk;
    }
}

// info scaled to common units (the rotation times radius), decomposed:
// info = S^-1 V diag(lambda) V^T S^-1, the eigenvalues below ratio times
// the largest set to zero.
void weak_decomposition(const double info[3][3], double radius, double ratio, double v[3][3],
                        double lambda[3], double scale[3]) {
    scale[0] = scale[1] = 1.0;
    scale[2] = 1.0 / radius;
    double a[3][3];
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) {
            a[r][c] = info[r][c] * scale[r] * scale[c];
            v[r][c] = r == c ? 1.0 : 0.0;
        }
    for (int sweep = 0; sweep < 8; ++sweep) {
        jacobi_rotate(a, v, 0, 1);
        jacobi_rotate(a, v, 0, 2);
        jacobi_rotate(a, v, 1, 2);
    }
    const double top = std::fmax(a[0][0], std::fmax(a[1][1], a[2][2]));
    for (int k = 0; k < 3; ++k)
        lambda[k] = a[k][k] < ratio * top ? 0.0 : a[k][k];
}

}  // namespace

void drop_weak_directions(double info[3][3], double radius, double ratio) {
    double v[3][3], lambda[3], scale[3];
    weak_decomposition(info, radius, ratio, v, lambda, scale);
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) {
            double sum = 0;
            for (int k = 0; k < 3; ++k)
                sum += v[r][k] * lambda[k] * v[c][k];
            info[r][c] = sum / (scale[r] * scale[c]);
        }
}

bool solve_pseudo3(const double h[3][3], const double g[3], double radius, double ratio,
                   double x[3]) {
    double v[3][3], lambda[3], scale[3];
    weak_decomposition(h, radius, ratio, v, lambda, scale);
    // x = S V diag(1 / lambda) V^T S g, over the directions kept.
    double sg[3], y[3] = {0, 0, 0};
    for (int k = 0; k < 3; ++k)
        sg[k] = scale[k] * g[k];
    bool any = false;
    for (int k = 0; k < 3; ++k) {
        if (lambda[k] <= 0) continue;
        any = true;
        const double proj = v[0][k] * sg[0] + v[1][k] * sg[1] + v[2][k] * sg[2];
        for (int r = 0; r < 3; ++r)
            y[r] += v[r][k] * proj / lambda[k];
    }
    for (int r = 0; r < 3; ++r)
        x[r] = scale[r] * y[r];
    return any;
}

bool solve_sym3(const double h[3][3], const double g[3], double x[3]) {
    const double d = det3(h);
    const double diag = std::fabs(h[0][0] * h[1][1] * h[2][2]);
    // Relative to the diagonal: the entries mix metres and radians, so an
    // absolute threshold would mean nothing.
    if (!(d > 1e-12 * diag) || !(diag > 0)) return false;
    for (int col = 0; col < 3; ++col) {
        double m[3][3];
        for (int a = 0; a < 3; ++a)
            for (int b = 0; b < 3; ++b)
                m[a][b] = b == col ? g[a] : h[a][b];
        x[col] = det3(m) / d;
    }
    return true;
}

bool fuse_estimates(const Estimate3& a, const Estimate3& b, Estimate3& out) {
    double sum[3][3], g[3] = {0, 0, 0};
    double diff[3] = {b.x[0] - a.x[0], b.x[1] - a.x[1], b.x[2] - a.x[2]};
    diff[2] = std::remainder(diff[2], 2.0 * M_PI);
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) {
            sum[r][c] = a.info[r][c] + b.info[r][c];
            g[r] += b.info[r][c] * diff[c];
        }
    double step[3];
    if (!solve_sym3(sum, g, step)) {
        out = a;
        return false;
    }
    for (int r = 0; r < 3; ++r) {
        out.x[r] = a.x[r] + step[r];
        for (int c = 0; c < 3; ++c)
            out.info[r][c] = sum[r][c];
    }
    return true;
}

void pull_back_information(const double info[3][3], const double jac[3][3], double out[3][3]) {
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) {
            double s = 0;
            for (int a = 0; a < 3; ++a)
                for (int b = 0; b < 3; ++b)
                    s += jac[a][r] * info[a][b] * jac[b][c];
            out[r][c] = s;
        }
}

}  // namespace suelo::vo
