#include "map/floor_index.h"

#include <algorithm>
#include <cmath>

#if defined(__ARM_NEON)
#include <arm_neon.h>
#endif

namespace suelo::map {
namespace {

constexpr int kAngles = 64;         // samples around a ring
constexpr double kQuantum = 128.0;  // unit-norm components (below 0.5) to integers

int8_t quantize(double v) {
    return static_cast<int8_t>(
        std::clamp(std::lround(v * kQuantum), -long{kDescriptorMax}, long{kDescriptorMax}));
}

// The best dot product of descriptor d with any of n queries.
#if defined(__ARM_NEON)
// Products of components within +-63 summed six to a 16-bit lane stay
// below 2^15: one widening multiply and five accumulates a query.
int32_t best_dot(const int8_t* d, const int8_t* q, int n) {
    const int8x16_t d0 = vld1q_s8(d), d1 = vld1q_s8(d + 16), d2 = vld1q_s8(d + 32);
    int32_t best = INT32_MIN;
    for (int c = 0; c < n; ++c, q += kDescriptorBytes) {
        const int8x16_t q0 = vld1q_s8(q), q1 = vld1q_s8(q + 16), q2 = vld1q_s8(q + 32);
        int16x8_t acc = vmull_s8(vget_low_s8(d0), vget_low_s8(q0));
        acc = vmlal_s8(acc, vget_high_s8(d0), vget_high_s8(q0));
        acc = vmlal_s8(acc, vget_low_s8(d1), vget_low_s8(q1));
        acc = vmlal_s8(acc, vget_high_s8(d1), vget_high_s8(q1));
        acc = vmlal_s8(acc, vget_low_s8(d2), vget_low_s8(q2));
        acc = vmlal_s8(acc, vget_high_s8(d2), vget_high_s8(q2));
        const int64x2_t s = vpaddlq_s32(vpaddlq_s16(acc));
        best = std::max(best, static_cast<int32_t>(vgetq_lane_s64(s, 0) + vgetq_lane_s64(s, 1)));
    }
    return best;
}
#else
int32_t best_dot(const int8_t* d, const int8_t* q, int n) {
    int32_t best = INT32_MIN;
    for (int c = 0; c < n; ++c, q += kDescriptorBytes) {
        int32_t dot = 0;
        for (size_t i = 0; i < kDescriptorBytes; ++i)
            dot += static_cast<int32_t>(q[i]) * d[i];
        best = std::max(best, dot);
    }
    return best;
}
#endif

}  // namespace

FloorIndex::FloorIndex(const FloorGrid& grid, const IndexParams& p) : grid_(grid), p_(p) {
    if (grid.cells < 8 || !(grid.resolution_m > 0) || p.offset_steps < 0) return;
    box_ = std::max(1, static_cast<int>(std::lround(p.blur_m / grid.resolution_m)));
    offset_cells_ = p.offset_step_m / grid.resolution_m;
    // The outer ring about the farthest centre, a blur box inside the grid.
    const double room =
        grid.cells / 2.0 - 1 - box_ / 2.0 - offset_cells_ * p.offset_steps * M_SQRT2;
    ring_cells_ = std::min(p.ring_step_m / grid.resolution_m, room / kIndexRings);
    usable_ = ring_cells_ >= 1.0;
    if (!usable_) return;
    for (int i = 0; i < kIndexRings; ++i)
        for (int j = 0; j < kAngles; ++j) {
            const double r = (i + 1) * ring_cells_, a = 2 * M_PI * j / kAngles;
            ring_dx_.push_back(static_cast<float>(r * std::cos(a)));
            ring_dy_.push_back(static_cast<float>(r * std::sin(a)));
        }
    for (int m = 0; m < kIndexHarmonics; ++m)
        for (int j = 0; j < kAngles; ++j) {
            cos_.push_back(static_cast<float>(std::cos(2 * M_PI * m * j / kAngles)));
            sin_.push_back(static_cast<float>(std::sin(2 * M_PI * m * j / kAngles)));
        }
    const size_t n = static_cast<size_t>(grid.cells);
    blurred_.assign(n * n, 0.0f);
    sum_.assign((n + 1) * (n + 1), 0);
    count_.assign((n + 1) * (n + 1), 0);
    centres_ = (2 * p.offset_steps + 1) * (2 * p.offset_steps + 1);
    queries_.assign(static_cast<size_t>(centres_) * kDescriptorBytes, 0);
}

// The floor averaged over box x box cells (masked cells left out), zero
// mean and unit deviation over the cells not masked.
void FloorIndex::blur(const FloorImage& img) {
    const int n = grid_.cells, w = n + 1;
    double total = 0, sq = 0;
    int valid = 0;
    for (int r = 0; r < n; ++r) {
        int32_t row_sum = 0, row_count = 0;
        for (int c = 0; c < n; ++c) {
            const int v = img.pixels[static_cast<size_t>(r * n + c)];
            const bool ok = v != kMaskedCell;
            row_sum += ok ? v : 0, row_count += ok;
            total += ok ? v : 0, sq += ok ? double(v) * v : 0, valid += ok;
            sum_[(r + 1) * w + c + 1] = sum_[r * w + c + 1] + row_sum;
            count_[(r + 1) * w + c + 1] = count_[r * w + c + 1] + row_count;
        }
    }
    const double mean = valid ? total / valid : 0;
    const double var = valid ? sq / valid - mean * mean : 0;
    const double inv = var > 1e-9 ? 1 / std::sqrt(var) : 0;
    const int lo = box_ / 2, hi = box_ - lo;
    for (int r = 0; r < n; ++r)
        for (int c = 0; c < n; ++c) {
            const int r0 = std::max(0, r - lo), r1 = std::min(n, r + hi);
            const int c0 = std::max(0, c - lo), c1 = std::min(n, c + hi);
            const int32_t s =
                sum_[r1 * w + c1] - sum_[r0 * w + c1] - sum_[r1 * w + c0] + sum_[r0 * w + c0];
            const int32_t k = count_[r1 * w + c1] - count_[r0 * w + c1] - count_[r1 * w + c0] +
                              count_[r0 * w + c0];
            blurred_[static_cast<size_t>(r * n + c)] =
                k ? static_cast<float>((static_cast<double>(s) / k - mean) * inv) : 0.0f;
        }
}

// The descriptor about the cell (centre + dc, centre + dr): per ring its
// mean and harmonic magnitudes, zero mean and unit norm over all of them.
void FloorIndex::describe_at(double dc, double dr, int8_t* out) const {
    const int n = grid_.cells;
    const double c0 = n / 2.0 - 0.5 + dc, r0 = n / 2.0 - 0.5 + dr;
    double d[kDescriptorBytes];
    float ring[kAngles];
    for (int i = 0; i < kIndexRings; ++i) {
        for (int j = 0; j < kAngles; ++j) {
            const double u = c0 + ring_dx_[i * kAngles + j], v = r0 + ring_dy_[i * kAngles + j];
            const int u0 = std::clamp(static_cast<int>(std::floor(u)), 0, n - 2);
            const int v0 = std::clamp(static_cast<int>(std::floor(v)), 0, n - 2);
            const float fu = static_cast<float>(u - u0), fv = static_cast<float>(v - v0);
            const float* q = &blurred_[static_cast<size_t>(v0 * n + u0)];
            ring[j] =
                (1 - fv) * ((1 - fu) * q[0] + fu * q[1]) + fv * ((1 - fu) * q[n] + fu * q[n + 1]);
        }
        for (int m = 0; m < kIndexHarmonics; ++m) {
            float re = 0, im = 0;
            for (int j = 0; j < kAngles; ++j)
                re += ring[j] * cos_[m * kAngles + j], im += ring[j] * sin_[m * kAngles + j];
            d[i * kIndexHarmonics + m] = (m == 0 ? re : std::hypot(re, im)) / kAngles;
        }
    }
    double mean = 0, sq = 0;
    for (const double v : d)
        mean += v / kDescriptorBytes;
    for (const double v : d)
        sq += (v - mean) * (v - mean);
    const double inv = sq > 1e-12 ? 1 / std::sqrt(sq) : 0;
    for (size_t k = 0; k < kDescriptorBytes; ++k)
        out[k] = quantize((d[k] - mean) * inv);
}

void FloorIndex::describe(const FloorImage& img, FloorDescriptor& out) {
    out.fill(0);
    if (!usable_) return;
    blur(img);
    describe_at(0, 0, out.data());
}

size_t FloorIndex::search(const FloorImage& cur, const uint8_t* skip, IndexCandidate* out,
                          size_t max) {
    if (!usable_ || max == 0 || descriptors_.empty()) return 0;
    blur(cur);
    const int s = p_.offset_steps;
    int8_t* q = queries_.data();
    for (int dr = -s; dr <= s; ++dr)
        for (int dc = -s; dc <= s; ++dc, q += kDescriptorBytes)
            describe_at(dc * offset_cells_, dr * offset_cells_, q);
    size_t found = 0;
    for (size_t k = 0; k < size(); ++k) {
        if (skip && skip[k]) continue;
        const int32_t best = best_dot(descriptor(k), queries_.data(), centres_);
        if (found == max && best <= out[max - 1].score) continue;
        size_t pos = found < max ? found++ : max - 1;
        for (; pos > 0 && out[pos - 1].score < best; --pos)
            out[pos] = out[pos - 1];
        out[pos] = IndexCandidate{k, best};
    }
    return found;
}

}  // namespace suelo::map
