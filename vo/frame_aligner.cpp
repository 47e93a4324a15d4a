#include "vo/frame_aligner.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "vo/estimate_fusion.h"
#include "vo/kernels.h"

namespace suelo::vo {
namespace {

// W <- W o W(d)^-1, the inverse-compositional update: q' = R q + t about
// the centre, so R' = R R(d)^T and t' = t - R' t(d).
ImageWarp compose_inverse(const ImageWarp& w, const double d[3]) {
    ImageWarp out;
    out.theta = w.theta - d[2];
    const double c = std::cos(out.theta), s = std::sin(out.theta);
    out.tx = w.tx - (c * d[0] - s * d[1]);
    out.ty = w.ty - (s * d[0] + c * d[1]);
    return out;
}

// A general 3 x 3 solve (Cramer), for the warp's Jacobian: a downward
// camera turns the body's x into the image's -y, so its diagonal is ~0 and
// solve_sym3's test does not apply.
bool solve_general3(const double a[3][3], const double b[3], double x[3]) {
    auto det = [](const double m[3][3]) {
        return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
               m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
               m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    };
    const double d = det(a);
    if (!(std::fabs(d) > 1e-300) || !std::isfinite(d)) return false;
    for (int col = 0; col < 3; ++col) {
        double m[3][3];
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c)
                m[r][c] = c == col ? b[r] : a[r][c];
        x[col] = det(m) / d;
    }
    return true;
}

// The derivative along `along` (1: x, the row stride: y) by Scharr's
// kernel, per pixel: on the coarse level a joint or a vein is a few pixels
// wide, and a central difference there turns the gradient of 30 deg
// stripes by 1.3 deg (which leaks information along them); Scharr's
// smoothing across keeps it within 0.1 deg.
float scharr(const float* r, int along, int across) {
    auto d = [&](int o) { return r[o + along] - r[o - along]; };
    return (3.0f * d(-across) + 10.0f * d(0) + 3.0f * d(across)) / 32.0f;
}

}  // namespace

FrameAligner::FrameAligner(const FrameAlignParams& p, int level1_width, int level1_height) : p_(p) {
    const int down = p.level - 1;  // halvings from the half-resolution image
    w_ = level1_width >> down;
    h_ = level1_height >> down;
    cx_ = (w_ - 1) / 2.0;
    cy_ = (h_ - 1) / 2.0;
    const size_t n = static_cast<size_t>(w_) * h_;
    level_.resize(n);
    ref_.resize(n);
    cur_.resize(n);
    box_.resize(n);
    prefix_.resize(std::max(w_, h_) + 1);
    // Room for every intermediate level (at most a third of level 1).
    scratch_.resize(static_cast<size_t>(level1_width) * level1_height / 2 + 16);
    for (auto* v : {&qx_, &qy_, &t_, &jx_, &jy_, &jt_, &s_})
        v->resize(n);
}

void FrameAligner::build_level(const ImageView& level1, std::vector<float>& out) {
    ImageView src = level1;
    uint8_t* dst = scratch_.data();
    for (int k = 1; k < p_.level; ++k) {
        const int w = src.width / 2, h = src.height / 2;
        downsample2(src, dst, w);
        src = ImageView{dst, w, h, w};
        // Alternate between the two halves of the scratch buffer.
        dst = dst == scratch_.data() ? scratch_.data() + scratch_.size() / 2 + 8 : scratch_.data();
    }
    for (int y = 0; y < h_; ++y)
        std::memcpy(level_.data() + static_cast<size_t>(y) * w_, src.row(y), w_);
    high_pass(level_.data(), out);
}

void FrameAligner::high_pass(const uint8_t* in, std::vector<float>& out) {
    const int r = p_.high_pass_px;
    float* pre = prefix_.data();
    // The box mean, separably by running sums, the box cut at the edges.
    for (int y = 0; y < h_; ++y) {
        const uint8_t* row = in + static_cast<size_t>(y) * w_;
        pre[0] = 0;
        for (int x = 0; x < w_; ++x)
            pre[x + 1] = pre[x] + row[x];
        for (int x = 0; x < w_; ++x) {
            const int a = std::max(0, x - r), b = std::min(w_, x + r + 1);
            box_[static_cast<size_t>(y) * w_ + x] = (pre[b] - pre[a]) / (b - a);
        }
    }
    for (int x = 0; x < w_; ++x) {
        pre[0] = 0;
        for (int y = 0; y < h_; ++y)
            pre[y + 1] = pre[y] + box_[static_cast<size_t>(y) * w_ + x];
        for (int y = 0; y < h_; ++y) {
            const int a = std::max(0, y - r), b = std::min(h_, y + r + 1);
            const size_t i = static_cast<size_t>(y) * w_ + x;
            out[i] = in[i] - (pre[b] - pre[a]) / (b - a);
        }
    }
}

bool FrameAligner::masked(int x, int y, const FixedPatternMap* fixed) const {
    if (x < 1 || y < 1 || x >= w_ - 1 || y >= h_ - 1) return true;  // the gradient's neighbours
    const int s = 1 << p_.level;
    const int u0 = x * s, v0 = y * s;  // the full-resolution block it averages
    const int full_w = w_ * s, full_h = h_ * s;
    if (u0 < p_.border_px || v0 < p_.border_px || u0 + s > full_w - p_.border_px ||
        v0 + s > full_h - p_.border_px)
        return true;
    return fixed && fixed->excluded(u0, v0, u0 + s, v0 + s);
}

void FrameAligner::set_reference(const ImageView& level1, const FixedPatternMap* fixed) {
    build_level(level1, ref_);
    double sum = 0, sum2 = 0;
    int n = 0;
    for (int y = 0; y < h_; ++y)
        for (int x = 0; x < w_; ++x) {
            if (masked(x, y, fixed)) continue;
            const double v = ref_[static_cast<size_t>(y) * w_ + x];  // high-passed
            sum += v;
            sum2 += v * v;
            qx_[n] = static_cast<float>(x - cx_);
            qy_[n] = static_cast<float>(y - cy_);
            ++n;
        }
    n_ = 0;
    if (n < 16) return;
    const double mean = sum / n, var = sum2 / n - mean * mean;
    if (!(var > 0.25)) return;  // a blank frame: nothing to align
    const float inv = static_cast<float>(1.0 / std::sqrt(var));
    const float m = static_cast<float>(mean);
    for (int i = 0; i < n; ++i) {
        const int x = static_cast<int>(qx_[i] + cx_), y = static_cast<int>(qy_[i] + cy_);
        const float* r = ref_.data() + static_cast<size_t>(y) * w_ + x;
        t_[i] = (r[0] - m) * inv;
        jx_[i] = scharr(r, 1, w_) * inv;
        jy_[i] = scharr(r, w_, 1) * inv;
        jt_[i] = -jx_[i] * qy_[i] + jy_[i] * qx_[i];  // d/dtheta of R q at theta = 0
    }
    n_ = n;
}

bool FrameAligner::sample_current(const ImageWarp& w, double& mean, double& inv_std) {
    const float c = static_cast<float>(std::cos(w.theta)),
                s = static_cast<float>(std::sin(w.theta));
    const float ox = static_cast<float>(cx_ + w.tx), oy = static_cast<float>(cy_ + w.ty);
    const float xmax = static_cast<float>(w_ - 1), ymax = static_cast<float>(h_ - 1);
    double sum = 0, sum2 = 0;
    int count = 0;
    for (int i = 0; i < n_; ++i) {
        const float X = ox + c * qx_[i] - s * qy_[i], Y = oy + s * qx_[i] + c * qy_[i];
        if (!(X >= 0.0f && Y >= 0.0f && X < xmax && Y < ymax)) {
            s_[i] = NAN;
            continue;
        }
        const int ix = static_cast<int>(X), iy = static_cast<int>(Y);
        const float fx = X - ix, fy = Y - iy;
        const float* r0 = cur_.data() + static_cast<size_t>(iy) * w_ + ix;
        const float a = r0[0] + (r0[1] - r0[0]) * fx;
        const float b = r0[w_] + (r0[w_ + 1] - r0[w_]) * fx;
        const float v = a + (b - a) * fy;
        s_[i] = v;
        sum += v;
        sum2 += static_cast<double>(v) * v;
        ++count;
    }
    if (count < p_.min_valid * n_ || count < 16) return false;
    mean = sum / count;
    const double var = sum2 / count - mean * mean;
    if (!(var > 0.25)) return false;
    inv_std = 1.0 / std::sqrt(var);
    return true;
}

bool FrameAligner::step(const ImageWarp& w, double sigma, double h[3][3], double g[3], double& rr,
                        double& wsum) {
    double mean = 0, inv_std = 1;
    if (!sample_current(w, mean, inv_std)) return false;
    double hxx = 0, hxy = 0, hxt = 0, hyy = 0, hyt = 0, htt = 0, gx = 0, gy = 0, gt = 0;
    rr = wsum = 0;
    const double k = p_.huber * sigma;
    for (int i = 0; i < n_; ++i) {
        if (std::isnan(s_[i])) continue;
        const double r = (s_[i] - mean) * inv_std - t_[i];
        // Huber: quadratic within k, linear beyond (the first step unweighted).
        const double a = std::fabs(r);
        const double wt = sigma > 0 && a > k ? k / a : 1.0;
        const double jx = jx_[i], jy = jy_[i], jt = jt_[i];
        const double wr = wt * r;
        gx += jx * wr;
        gy += jy * wr;
        gt += jt * wr;
        hxx += wt * jx * jx;
        hxy += wt * jx * jy;
        hxt += wt * jx * jt;
        hyy += wt * jy * jy;
        hyt += wt * jy * jt;
        htt += wt * jt * jt;
        rr += wr * r;
        wsum += wt;
    }
    const double hh[3][3] = {{hxx, hxy, hxt}, {hxy, hyy, hyt}, {hxt, hyt, htt}};
    std::memcpy(h, hh, sizeof hh);
    g[0] = gx;
    g[1] = gy;
    g[2] = gt;
    return wsum > 0;
}

FrameAlignResult FrameAligner::align(const ImageView& level1, const ImageWarp& seed) {
    FrameAlignResult out;
    if (n_ < 16) return out;
    build_level(level1, cur_);
    ImageWarp w = seed;
    double sigma = 0, h[3][3], g[3], rr = 0, wsum = 0;
    // The reach of a rotation: the farthest pixel from the centre.
    const double radius = std::hypot(cx_, cy_);
    for (int it = 0; it < p_.iterations; ++it) {
        if (!step(w, sigma, h, g, rr, wsum)) return out;
        double d[3];
        if (!solve_pseudo3(h, g, radius, p_.min_direction_ratio, d)) return out;
        sigma = std::sqrt(rr / wsum);
        w = compose_inverse(w, d);
        out.iterations = it + 1;
        if (std::hypot(d[0], d[1]) + std::fabs(d[2]) * radius < 0.01) break;
    }
    // Beyond its reach the alignment has found another minimum (or none):
    // a neighbouring vein, a joint taken for the next one.
    if (std::hypot(w.tx - seed.tx, w.ty - seed.ty) + std::fabs(w.theta - seed.theta) * radius >
        p_.max_correction_px / (1 << p_.level))
        return out;
    // The information at the optimum: the last step's Hessian (the
    // template's, weighted) over the residual variance.
    if (!step(w, sigma, h, g, rr, wsum)) return out;
    const double var = rr / wsum;
    if (!(var > 0)) return out;
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c)
            out.info[r][c] = h[r][c] / (var * p_.info_deflation);
    drop_weak_directions(out.info, radius, p_.min_direction_ratio);
    out.rms = std::sqrt(var);
    out.warp = w;
    out.used = static_cast<int>(wsum + 0.5);
    out.ok = true;
    return out;
}

FrameMotionModel::FrameMotionModel(const CameraGeometry& cam, int width, int height, int level)
    : cam_(cam) {
    scale_ = 1 << level;
    offset_ = (scale_ - 1) / 2.0;
    cx_ = ((width >> level) - 1) / 2.0;
    cy_ = ((height >> level) - 1) / 2.0;
    for (int j = 0; j < 4; ++j)
        for (int i = 0; i < 4; ++i) {
            const double u = width * (i + 0.5) / 4, v = height * (j + 0.5) / 4;
            double X = 0, Y = 0;
            if (!pixel_to_floor(cam, u, v, X, Y)) continue;
            fx_[n_] = X;
            fy_[n_] = Y;
            ux_[n_] = (u - offset_) / scale_ - cx_;
            uy_[n_] = (v - offset_) / scale_ - cy_;
            ++n_;
        }
}

ImageWarp FrameMotionModel::warp_for(const Se2& m) const {
    // Where each grid point's floor point is seen after the motion: Q = R(-yaw) (P - t).
    const double c = std::cos(m.yaw), s = std::sin(m.yaw);
    std::array<double, kGrid> bx{}, by{};
    bool ok[kGrid] = {};
    double max = 0, may = 0, mbx = 0, mby = 0;
    int k = 0;
    for (int i = 0; i < n_; ++i) {
        const double px = fx_[i] - m.x, py = fy_[i] - m.y;
        double u = 0, v = 0;
        if (!floor_to_pixel(cam_, c * px + s * py, -s * px + c * py, u, v)) continue;
        bx[i] = (u - offset_) / scale_ - cx_;
        by[i] = (v - offset_) / scale_ - cy_;
        ok[i] = true;
        max += ux_[i];
        may += uy_[i];
        mbx += bx[i];
        mby += by[i];
        ++k;
    }
    ImageWarp w;
    if (k < 2) return w;
    max /= k, may /= k, mbx /= k, mby /= k;
    double dot = 0, cross = 0;
    for (int i = 0; i < n_; ++i) {
        if (!ok[i]) continue;
        const double ax = ux_[i] - max, ay = uy_[i] - may, ex = bx[i] - mbx, ey = by[i] - mby;
        dot += ax * ex + ay * ey;
        cross += ax * ey - ay * ex;
    }
    w.theta = std::atan2(cross, dot);
    const double cw = std::cos(w.theta), sw = std::sin(w.theta);
    w.tx = mbx - (cw * max - sw * may);
    w.ty = mby - (sw * max + cw * may);
    return w;
}

void FrameMotionModel::jacobian(const Se2& m, double jac[3][3]) const {
    const double step[3] = {1e-5, 1e-5, 1e-5};  // m, m, rad: a few hundredths of a pixel
    for (int col = 0; col < 3; ++col) {
        Se2 a = m, b = m;
        double* pa = col == 0 ? &a.x : col == 1 ? &a.y : &a.yaw;
        double* pb = col == 0 ? &b.x : col == 1 ? &b.y : &b.yaw;
        *pa += step[col];
        *pb -= step[col];
        const ImageWarp wa = warp_for(a), wb = warp_for(b);
        jac[0][col] = (wa.tx - wb.tx) / (2 * step[col]);
        jac[1][col] = (wa.ty - wb.ty) / (2 * step[col]);
        jac[2][col] = (wa.theta - wb.theta) / (2 * step[col]);
    }
}

bool FrameMotionModel::motion_for(const ImageWarp& w, const Se2& seed, Se2& motion,
                                  double jac[3][3]) const {
    if (n_ < 4) return false;
    motion = seed;
    // The map is nearly linear over a frame's motion: two Newton steps.
    for (int it = 0; it < 2; ++it) {
        const ImageWarp at = warp_for(motion);
        jacobian(motion, jac);
        const double e[3] = {w.tx - at.tx, w.ty - at.ty,
                             std::remainder(w.theta - at.theta, 2 * M_PI)};
        double d[3];
        if (!solve_general3(jac, e, d)) return false;
        motion.x += d[0];
        motion.y += d[1];
        motion.yaw += d[2];
    }
    return std::isfinite(motion.x) && std::isfinite(motion.y) && std::isfinite(motion.yaw);
}

}  // namespace suelo::vo
