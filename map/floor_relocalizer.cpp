#include "map/floor_relocalizer.h"

#include <algorithm>
#include <cmath>

namespace suelo::map {
namespace {

constexpr int kBox = 4;      // fine cells per coarse cell, a side
constexpr int kMinDisc = 5;  // coarse cells: a smaller template tells too little apart
constexpr int kLanes = 8;    // column shifts scored together: 2 shift_cells + 1 at most

}  // namespace

FloorRelocalizer::FloorRelocalizer(const FloorGrid& grid, const RelocalizeParams& p)
    : grid_(grid), p_(p) {
    half_ = grid.cells >= 2 * kBox ? (grid.cells / 2 - kBox / 2) / kBox : 0;
    side_ = 2 * half_ + 1;
    // The disc at every shift inside the keyframe: smaller on a small grid.
    const int rad = std::min(p.disc_cells, half_ - p.shift_cells);
    usable_ = grid.cells % 2 == 0 && rad >= kMinDisc && p.shift_cells >= 0 &&
              2 * p.shift_cells + 1 <= kLanes && p.yaw_step_deg > 0;
    if (!usable_) return;
    for (int b = -rad; b <= rad; ++b) {
        const int w = static_cast<int>(std::floor(std::sqrt(rad * rad - b * b)));
        runs_.push_back(Run{b, -w, 2 * w + 1});
        samples_ += static_cast<size_t>(2 * w + 1);
    }
    yaws_ = static_cast<size_t>(std::lround(360.0 / p.yaw_step_deg));
    templates_.assign(yaws_ * samples_, 0.0f);
    cur_coarse_.assign(static_cast<size_t>(side_) * side_, 0.0f);
    one_key_.assign(static_cast<size_t>(side_) * side_ + kLanes, 0.0f);
    const size_t shifts = static_cast<size_t>(2 * p.shift_cells + 1);
    one_inv_norm_.assign(shifts * shifts, 0.0f);
}

int FloorRelocalizer::min_cells(const RelocalizeParams& p) {
    return 2 * (kBox * (kMinDisc + p.shift_cells) + kBox / 2);
}

// Coarse cell (cc, r) (fractional) as a body-frame floor point: coarse cell
// half is the grid's centre.
void FloorRelocalizer::coarse_to_floor(double cc, double cr, double& X, double& Y) const {
    const double f0 = grid_.cells / 2.0 - 0.5;
    grid_.to_floor(f0 + kBox * (cc - half_), f0 + kBox * (cr - half_), X, Y);
}

// The 4 x 4 box means about the centre, of the cells not masked; a box
// wholly masked takes the mean of the others (it then adds nothing to a
// zero-mean correlation but its share of the spread).
void FloorRelocalizer::coarse(const FloorImage& img, float* out) const {
    const int n = grid_.cells, first = n / 2 - kBox / 2 - kBox * half_;
    double total = 0;
    int boxes = 0;
    for (int j = 0; j < side_; ++j)
        for (int i = 0; i < side_; ++i) {
            int sum = 0, count = 0;
            const uint8_t* p = img.pixels.data() + (first + kBox * j) * n + first + kBox * i;
            for (int y = 0; y < kBox; ++y)
                for (int x = 0; x < kBox; ++x)
                    if (p[y * n + x] != kMaskedCell) sum += p[y * n + x], ++count;
            out[j * side_ + i] = count ? static_cast<float>(sum) / count : -1.0f;
            if (count) total += out[j * side_ + i], ++boxes;
        }
    const float mean = boxes ? static_cast<float>(total / boxes) : 0.0f;
    for (int k = 0; k < side_ * side_; ++k)
        if (out[k] < 0) out[k] = mean;
}

// Per shift of the search: 1 / |key - mean| over the disc there.
void FloorRelocalizer::shift_norms(const float* k, float* out) const {
    const int s = p_.shift_cells;
    for (int dr = -s; dr <= s; ++dr)
        for (int dc = -s; dc <= s; ++dc) {
            double sum = 0, sq = 0;
            for (const Run& run : runs_) {
                const float* row = k + (half_ + dr + run.row) * side_ + half_ + dc + run.col0;
                for (int i = 0; i < run.len; ++i)
                    sum += row[i], sq += static_cast<double>(row[i]) * row[i];
            }
            const double var = sq - sum * sum / static_cast<double>(samples_);
            *out++ = var > 1e-6 ? static_cast<float>(1.0 / std::sqrt(var)) : 0.0f;
        }
}

void FloorRelocalizer::add(const FloorImage& key) {
    if (!usable_) return;
    const size_t img = static_cast<size_t>(side_) * side_;
    const size_t shifts = static_cast<size_t>(2 * p_.shift_cells + 1) * (2 * p_.shift_cells + 1);
    // kLanes more: the lanes past the last shift read beyond a row's end
    // (into the next row, never used), and past the last image's.
    key_images_.resize((keys_ + 1) * img + kLanes);
    key_inv_norm_.resize((keys_ + 1) * shifts);
    float* k = &key_images_[keys_ * img];
    coarse(key, k);
    shift_norms(k, &key_inv_norm_[keys_ * shifts]);
    ++keys_;
}

bool FloorRelocalizer::peak(const FloorImage& key, size_t k, RelocalizeHypothesis& out) {
    if (!usable_) return false;
    coarse(key, one_key_.data());
    shift_norms(one_key_.data(), one_inv_norm_.data());
    const Peak pk = best_peak(one_key_.data(), one_inv_norm_.data());
    if (pk.score < p_.min_score) return false;
    out = RelocalizeHypothesis{k, key_from_current(pk), pk.score};
    return true;
}

// One template per yaw: the current floor at the disc's points seen from a
// keyframe turned by that yaw (a current point p lands on R p + t, so the
// keyframe's disc point D about the centre g holds the current's g + R^T D).
void FloorRelocalizer::build_templates(const FloorImage& cur) {
    coarse(cur, cur_coarse_.data());
    double gx, gy;
    coarse_to_floor(half_, half_, gx, gy);
    const double f0 = grid_.cells / 2.0 - 0.5;
    for (size_t y = 0; y < yaws_; ++y) {
        const double yaw = static_cast<double>(y) * 2 * M_PI / static_cast<double>(yaws_);
        const double cs = std::cos(yaw), sn = std::sin(yaw);
        float* t = &templates_[y * samples_];
        size_t m = 0;
        double sum = 0;
        for (const Run& run : runs_)
            for (int a = run.col0; a < run.col0 + run.len; ++a) {
                double X, Y, c, r;
                coarse_to_floor(half_ + a, half_ + run.row, X, Y);
                const double dx = X - gx, dy = Y - gy;
                grid_.to_cell(gx + cs * dx + sn * dy, gy - sn * dx + cs * dy, c, r);
                const double u = (c - f0) / kBox + half_, v = (r - f0) / kBox + half_;
                const int u0 = std::clamp(static_cast<int>(std::floor(u)), 0, side_ - 2);
                const int v0 = std::clamp(static_cast<int>(std::floor(v)), 0, side_ - 2);
                const double fu = u - u0, fv = v - v0;
                const float* q = &cur_coarse_[v0 * side_ + u0];
                const double val = (1 - fv) * ((1 - fu) * q[0] + fu * q[1]) +
                                   fv * ((1 - fu) * q[side_] + fu * q[side_ + 1]);
                t[m++] = static_cast<float>(val);
                sum += val;
            }
        const double mean = sum / static_cast<double>(samples_);
        double sq = 0;
        for (size_t i = 0; i < samples_; ++i) {
            t[i] -= static_cast<float>(mean);
            sq += static_cast<double>(t[i]) * t[i];
        }
        const float inv = sq > 1e-6 ? static_cast<float>(1.0 / std::sqrt(sq)) : 0.0f;
        for (size_t i = 0; i < samples_; ++i)
            t[i] *= inv;
    }
}

// The best ZNCC of any template at any shift over one keyframe. For each
// template sample, the products with the keyframe at every column shift
// at once (kLanes independent sums: vectorized, no reassociation).
FloorRelocalizer::Peak FloorRelocalizer::best_peak(const float* key, const float* inv_norm) const {
    Peak best;
    const int s = p_.shift_cells, shifts = 2 * s + 1;
    for (size_t y = 0; y < yaws_; ++y) {
        const float* tmpl = &templates_[y * samples_];
        for (int dr = -s; dr <= s; ++dr) {
            float acc[kLanes] = {};
            const float* t = tmpl;
            for (const Run& run : runs_) {
                const float* row = key + (half_ + dr + run.row) * side_ + half_ - s + run.col0;
                for (int i = 0; i < run.len; ++i) {
                    const float tv = t[i];
                    for (int l = 0; l < kLanes; ++l)
                        acc[l] += row[i + l] * tv;
                }
                t += run.len;
            }
            for (int dc = 0; dc < shifts; ++dc) {
                const float inv = inv_norm[(dr + s) * shifts + dc];
                const double z = static_cast<double>(acc[dc]) * inv;
                if (inv != 0.0f && z > best.score) best = Peak{z, static_cast<int>(y), dc - s, dr};
            }
        }
    }
    return best;
}

// The peak as T_kc: the current centre g lands on the keyframe's coarse
// cell (half + dc, half + dr), turned by the peak's yaw.
Se2 FloorRelocalizer::key_from_current(const Peak& p) const {
    double gx, gy, px, py;
    coarse_to_floor(half_, half_, gx, gy);
    coarse_to_floor(half_ + p.dc, half_ + p.dr, px, py);
    const double yaw = static_cast<double>(p.yaw) * 2 * M_PI / static_cast<double>(yaws_);
    const double cs = std::cos(yaw), sn = std::sin(yaw);
    return Se2{px - (cs * gx - sn * gy), py - (sn * gx + cs * gy), std::remainder(yaw, 2 * M_PI)};
}

bool FloorRelocalizer::same_place(const Se2& a, const Se2& b) const {
    return std::hypot(a.x - b.x, a.y - b.y) < p_.same_place_m &&
           std::fabs(std::remainder(a.yaw - b.yaw, 2 * M_PI)) < p_.same_place_deg * M_PI / 180;
}

// Into the list best first: dropped when a better peak puts the robot at
// the same place, else taking the place of the worse ones there.
size_t FloorRelocalizer::insert(const RelocalizeHypothesis& h, const Se2* key_pose,
                                RelocalizeHypothesis* out, size_t found, size_t max) const {
    const Se2 at = compose(key_pose[h.keyframe], h.key_from_current);
    size_t kept = 0;
    for (size_t i = 0; i < found; ++i) {
        const bool same =
            same_place(at, compose(key_pose[out[i].keyframe], out[i].key_from_current));
        if (same && out[i].score >= h.score) return found;
        if (!same) out[kept++] = out[i];
    }
    size_t pos = 0;
    while (pos < kept && out[pos].score >= h.score)
        ++pos;
    if (pos >= max) return kept;
    if (kept == max) --kept;
    for (size_t i = kept; i > pos; --i)
        out[i] = out[i - 1];
    out[pos] = h;
    return kept + 1;
}

size_t FloorRelocalizer::search(const FloorImage& cur, const Se2* key_pose, const uint8_t* skip,
                                RelocalizeHypothesis* out, size_t max) {
    if (!usable_ || keys_ == 0 || max == 0) return 0;
    build_templates(cur);
    const size_t img = static_cast<size_t>(side_) * side_;
    const size_t shifts = static_cast<size_t>(2 * p_.shift_cells + 1) * (2 * p_.shift_cells + 1);
    size_t found = 0;
    for (size_t k = 0; k < keys_; ++k) {
        if (skip && skip[k]) continue;
        const Peak pk = best_peak(&key_images_[k * img], &key_inv_norm_[k * shifts]);
        if (pk.score >= p_.min_score)
            found = insert(RelocalizeHypothesis{k, key_from_current(pk), pk.score}, key_pose, out,
                           found, max);
    }
    return found;
}

}  // namespace suelo::map
