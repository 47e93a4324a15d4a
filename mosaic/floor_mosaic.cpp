#include "mosaic/floor_mosaic.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <utility>

namespace suelo::mosaic {
namespace {

// A mosaic pixel counts as already seen when its weight is at least this
// (a third of one frame's interior): the thin rims of earlier frames are
// too noisy to match a new one against.
constexpr float kSeenWeight = 0.3f;
// A frame's gain is measured when it overlaps the mosaic on at least this
// many pixels and this share of its own; else the previous frame's stands.
constexpr size_t kMinOverlapPx = 64;
constexpr double kMinOverlapShare = 0.05;

void floor_point(const RobotPose& pose, double bx, double by, double& x, double& y) {
    const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
    x = pose.x + c * bx - s * by;
    y = pose.y + s * bx + c * by;
}

float bilinear(const std::vector<float>& img, int width, double u, double v) {
    const int u0 = static_cast<int>(u), v0 = static_cast<int>(v);
    const float fu = static_cast<float>(u - u0), fv = static_cast<float>(v - v0);
    const float* p = img.data() + static_cast<size_t>(v0) * width + u0;
    const float top = p[0] + fu * (p[1] - p[0]);
    const float bottom = p[width] + fu * (p[width + 1] - p[width]);
    return top + fv * (bottom - top);
}

}  // namespace

void FloorBox::add(double x, double y) {
    min_x = std::min(min_x, x);
    max_x = std::max(max_x, x);
    min_y = std::min(min_y, y);
    max_y = std::max(max_y, y);
}

void FloorBox::add(const FloorBox& b) {
    if (b.empty()) return;
    add(b.min_x, b.min_y);
    add(b.max_x, b.max_y);
}

CameraGeometry tilted_camera(const CameraGeometry& cam, double roll, double pitch) {
    if (roll == 0.0 && pitch == 0.0) return cam;
    const double cr = std::cos(roll), sr = std::sin(roll), cp = std::cos(pitch),
                 sp = std::sin(pitch);
    // Ry(pitch) Rx(roll), row-major.
    const double t[9] = {cp, sp * sr, sp * cr, 0, cr, -sr, -sp, cp * sr, cp * cr};
    CameraGeometry out = cam;
    for (int r = 0; r < 3; ++r) {
        for (int k = 0; k < 3; ++k)
            out.R_bc[r * 3 + k] = t[r * 3] * cam.R_bc[k] + t[r * 3 + 1] * cam.R_bc[3 + k] +
                                  t[r * 3 + 2] * cam.R_bc[6 + k];
        out.t_bc[r] =
            t[r * 3] * cam.t_bc[0] + t[r * 3 + 1] * cam.t_bc[1] + t[r * 3 + 2] * cam.t_bc[2];
    }
    return out;
}

FloorBox frame_footprint(const CameraGeometry& level, int width, int height,
                         const RobotPose& pose) {
    const CameraGeometry cam = tilted_camera(level, pose.roll, pose.pitch);
    FloorBox box;
    constexpr int kSteps = 8;
    const double w = width - 1, h = height - 1;
    for (int i = 0; i <= kSteps; ++i) {
        const double a = static_cast<double>(i) / kSteps;
        const double border[4][2] = {{a * w, 0}, {a * w, h}, {0, a * h}, {w, a * h}};
        for (const auto& uv : border) {
            double bx = 0, by = 0, x = 0, y = 0;
            if (!pixel_to_floor(cam, uv[0], uv[1], bx, by)) continue;
            floor_point(pose, bx, by, x, y);
            box.add(x, y);
        }
    }
    return box;
}

namespace {

// Pixels across `extent_m` with a pixel of margin each side, in double
// first: a far pose (1e6 m at 0.1 mm/px) would overflow int, and a cast
// out of range is undefined (it gave a negative size). INT_MAX stands for
// "too many", which the caller refuses.
int pixels_across(double extent_m, double m_per_px) {
    const double px = std::ceil(extent_m / m_per_px) + 2;
    return px >= 0 && px < static_cast<double>(INT_MAX) ? static_cast<int>(px) : INT_MAX;
}

}  // namespace

MosaicGrid grid_covering(const FloorBox& box, double m_per_px) {
    MosaicGrid g;
    g.m_per_px = m_per_px;
    // One pixel of margin on every side.
    g.top_x = box.max_x + m_per_px;
    g.left_y = box.max_y + m_per_px;
    g.height = pixels_across(box.max_x - box.min_x, m_per_px);
    g.width = pixels_across(box.max_y - box.min_y, m_per_px);
    return g;
}

FloorMosaic::FloorMosaic(const MosaicGrid& grid, const CameraGeometry& cam, int frame_width,
                         int frame_height, std::vector<float> flat_gain)
    : grid_(grid), cam_(cam), fw_(frame_width), fh_(frame_height), flat_(std::move(flat_gain)) {
    const size_t n = static_cast<size_t>(grid.width) * grid.height;
    sum_.assign(n, 0.0f);
    weight_.assign(n, 0.0f);
    frame_.assign(static_cast<size_t>(fw_) * fh_, 0.0f);
    inv_ramp_ = 1.0 / std::max(1.0, std::min(fw_, fh_) / 8.0);
}

FrameFit FloorMosaic::add(const uint8_t* grey, const RobotPose& pose) {
    correct(grey);
    warp(pose);
    FrameFit fit;
    fit.samples = samples_.size();
    fit.gain = overlap_gain(fit.overlap);
    fit.residual = overlap_residual(fit.gain);
    accumulate(fit.gain);
    last_gain_ = fit.gain;
    return fit;
}

void FloorMosaic::correct(const uint8_t* grey) {
    for (size_t i = 0; i < frame_.size(); ++i)
        frame_[i] = flat_.empty() ? grey[i] : grey[i] * flat_[i];
}

// Every mosaic pixel whose floor point the frame saw, with its value.
void FloorMosaic::warp(const RobotPose& pose) {
    samples_.clear();
    const FloorBox box = frame_footprint(cam_, fw_, fh_, pose);
    if (box.empty()) return;
    double c0 = 0, r0 = 0, c1 = 0, r1 = 0;
    grid_.to_pixel(box.max_x, box.max_y, c0, r0);
    grid_.to_pixel(box.min_x, box.min_y, c1, r1);
    const int col0 = std::max(0, static_cast<int>(std::floor(c0)));
    const int col1 = std::min(grid_.width - 1, static_cast<int>(std::ceil(c1)));
    const int row0 = std::max(0, static_cast<int>(std::floor(r0)));
    const int row1 = std::min(grid_.height - 1, static_cast<int>(std::ceil(r1)));
    const CameraGeometry cam = tilted_camera(cam_, pose.roll, pose.pitch);
    for (int row = row0; row <= row1; ++row)
        warp_row(row, col0, col1, pose, cam);
}

// The frame pixel that sees each mosaic pixel of the row, exactly at every
// kKnot-th one and linearly in between (the map is smooth: off by < 0.01 px
// for the lenses used, at an eighth of the cost).
void FloorMosaic::warp_row(int row, int col0, int col1, const RobotPose& pose,
                           const CameraGeometry& cam) {
    constexpr int kKnot = 8;
    const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
    auto frame_pixel = [&](int col, double& u, double& v) {
        double x = 0, y = 0;
        grid_.to_floor(col, row, x, y);
        // Floor -> body frame: the inverse of the pose.
        const double dx = x - pose.x, dy = y - pose.y;
        return floor_to_pixel(cam, c * dx + s * dy, -s * dx + c * dy, u, v);
    };
    double ua = 0, va = 0;
    bool a_ok = frame_pixel(col0, ua, va);
    for (int k0 = col0; k0 <= col1; k0 += kKnot) {
        const int k1 = std::min(k0 + kKnot, col1 + 1);
        double ub = 0, vb = 0;
        const bool b_ok = frame_pixel(k1, ub, vb);
        for (int col = k0; a_ok && b_ok && col < k1; ++col) {
            const double f = static_cast<double>(col - k0) / (k1 - k0);
            const double u = ua + f * (ub - ua), v = va + f * (vb - va);
            if (!(u >= 0 && v >= 0 && u < fw_ - 1 && v < fh_ - 1)) continue;
            const uint32_t index = static_cast<uint32_t>(row) * grid_.width + col;
            samples_.push_back(Sample{index, bilinear(frame_, fw_, u, v), feather(u, v)});
        }
        ua = ub;
        va = vb;
        a_ok = b_ok;
    }
}

// 1 inside, falling to near 0 over the outer eighth of the image.
float FloorMosaic::feather(double u, double v) const {
    const double edge = std::min(std::min(u, fw_ - 1 - u), std::min(v, fh_ - 1 - v));
    return static_cast<float>(std::min(1.0, (edge + 1.0) * inv_ramp_));
}

// The ratio of the mosaic's sum to the frame's over the pixels both saw:
// the exposure that makes the frame look like the mosaic there.
double FloorMosaic::overlap_gain(size_t& overlap) const {
    double mosaic = 0, frame = 0;
    overlap = 0;
    for (const Sample& s : samples_) {
        if (weight_[s.index] < kSeenWeight) continue;
        mosaic += sum_[s.index] / weight_[s.index];
        frame += s.value;
        ++overlap;
    }
    const bool enough =
        overlap >= kMinOverlapPx && overlap >= kMinOverlapShare * samples_.size() && frame > 0;
    return enough ? mosaic / frame : last_gain_;
}

double FloorMosaic::overlap_residual(double gain) const {
    double total = 0;
    size_t n = 0;
    for (const Sample& s : samples_) {
        if (weight_[s.index] < kSeenWeight) continue;
        total += std::fabs(gain * s.value - sum_[s.index] / weight_[s.index]);
        ++n;
    }
    return n ? total / static_cast<double>(n) : 0.0;
}

void FloorMosaic::accumulate(double gain) {
    const float g = static_cast<float>(gain);
    for (const Sample& s : samples_) {
        sum_[s.index] += s.weight * g * s.value;
        weight_[s.index] += s.weight;
    }
}

bool FloorMosaic::value_at(int col, int row, float& value) const {
    const size_t i = static_cast<size_t>(row) * grid_.width + col;
    if (weight_[i] <= 0.0f) return false;
    value = sum_[i] / weight_[i];
    return true;
}

double FloorMosaic::mean_gradient() const {
    double total = 0;
    size_t n = 0;
    for (int row = 0; row + 1 < grid_.height; ++row)
        for (int col = 0; col + 1 < grid_.width; ++col) {
            float a = 0, right = 0, below = 0;
            if (!value_at(col, row, a) || !value_at(col + 1, row, right) ||
                !value_at(col, row + 1, below))
                continue;
            total += std::fabs(right - a) + std::fabs(below - a);
            ++n;
        }
    return n ? total / static_cast<double>(n) : 0.0;
}

size_t FloorMosaic::memory_bytes() const {
    return (sum_.capacity() + weight_.capacity() + frame_.capacity() + flat_.capacity()) *
               sizeof(float) +
           samples_.capacity() * sizeof(Sample);
}

RgbImage render(const FloorMosaic& m, Rgb background) {
    RgbImage img;
    img.width = m.grid().width;
    img.height = m.grid().height;
    img.pixels.resize(static_cast<size_t>(img.width) * img.height * 3);
    uint8_t* p = img.pixels.data();
    for (int row = 0; row < img.height; ++row)
        for (int col = 0; col < img.width; ++col, p += 3) {
            float v = 0;
            if (!m.value_at(col, row, v)) {
                p[0] = background.r;
                p[1] = background.g;
                p[2] = background.b;
                continue;
            }
            p[0] = p[1] = p[2] = static_cast<uint8_t>(std::lround(std::clamp(v, 0.0f, 255.0f)));
        }
    return img;
}

namespace {

void paint(RgbImage& img, double col, double row, Rgb colour, int width_px) {
    // Off the image (a wild pose far away): nothing to paint, and no cast
    // of a value beyond int.
    if (!(col > -width_px && col < img.width + width_px && row > -width_px &&
          row < img.height + width_px))
        return;
    const int c0 = static_cast<int>(std::lround(col - 0.5 * (width_px - 1)));
    const int r0 = static_cast<int>(std::lround(row - 0.5 * (width_px - 1)));
    for (int r = std::max(0, r0); r < std::min(img.height, r0 + width_px); ++r)
        for (int c = std::max(0, c0); c < std::min(img.width, c0 + width_px); ++c) {
            uint8_t* p = img.pixels.data() + (static_cast<size_t>(r) * img.width + c) * 3;
            p[0] = colour.r;
            p[1] = colour.g;
            p[2] = colour.b;
        }
}

}  // namespace

void draw_path(RgbImage& img, const MosaicGrid& grid, const std::vector<RobotPose>& path,
               Rgb colour, int width_px) {
    for (size_t i = 0; i < path.size(); ++i) {
        double c1 = 0, r1 = 0;
        grid.to_pixel(path[i].x, path[i].y, c1, r1);
        if (i == 0) {
            paint(img, c1, r1, colour, width_px);
            continue;
        }
        double c0 = 0, r0 = 0;
        grid.to_pixel(path[i - 1].x, path[i - 1].y, c0, r0);
        // Half-pixel steps along the segment; a segment far outside the
        // image (a wild pose) is not walked pixel by pixel.
        const double len = std::hypot(c1 - c0, r1 - r0);
        if (len > 4.0 * (img.width + img.height)) continue;
        const int steps = static_cast<int>(std::ceil(2.0 * len));
        for (int k = 1; k <= steps; ++k) {
            const double a = static_cast<double>(k) / steps;
            paint(img, c0 + a * (c1 - c0), r0 + a * (r1 - r0), colour, width_px);
        }
    }
}

}  // namespace suelo::mosaic
