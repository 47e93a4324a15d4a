#include "hal/sim/sim_camera.h"

#include <turbojpeg.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace suelo::sim {

SimCamera::SimCamera(const CameraParams& p, SimWorld& world, const FloorRaster& floor,
                     hal::Clock& clock, hal::TimeNs first_frame)
    : p_(p),
      world_(world),
      floor_(floor),
      relief_(p.seed * 7 + 1, p.relief_m, p.relief_wavelength_m),
      clock_(clock),
      next_(first_frame),
      first_(first_frame),
      period_(static_cast<hal::TimeNs>(std::llround(1e9 / p.fps))),
      rng_(p.seed ? p.seed : 1) {
    const size_t n = static_cast<size_t>(p.width) * p.height;
    floor_x_.resize(n);
    floor_y_.resize(n);
    gain_.resize(n);
    accum_.resize(n);
    grey_.resize(n);
    for (int v = 0; v < p.height; ++v) {
        for (int u = 0; u < p.width; ++u) {
            const size_t i = static_cast<size_t>(v) * p.width + u;
            double X = 0, Y = 0;
            pixel_to_floor(p.geometry, u, v, X, Y);
            floor_x_[i] = static_cast<float>(X);
            floor_y_[i] = static_cast<float>(Y);
            // Natural vignetting: cos^4 of the ray's angle for k = 2.
            double uu = u, vv = v;
            if (p.geometry.distorted()) undistort_pixel(p.geometry, u, v, uu, vv);
            const double xn = (uu - p.geometry.cx) / p.geometry.fx;
            const double yn = (vv - p.geometry.cy) / p.geometry.fy;
            gain_[i] =
                static_cast<float>(std::pow(1.0 + xn * xn + yn * yn, -p.vignetting_exponent));
            if (p.shadow < 1.0 && v >= p.height - p.shadow_px)
                gain_[i] *= static_cast<float>(p.shadow);
        }
    }
    if (p.specular > 0.0) {
        fixed_.assign(n, 0.0f);
        const double s2 = 2.0 * p.specular_px * p.specular_px;
        for (int v = 0; v < p.height; ++v)
            for (int u = 0; u < p.width; ++u) {
                const double du = u - p.specular_x, dv = v - p.specular_y;
                fixed_[static_cast<size_t>(v) * p.width + u] =
                    static_cast<float>(p.specular * std::exp(-(du * du + dv * dv) / s2));
            }
    }
    if (p.mjpeg) {
        tj_ = tjInitCompress();
        jpeg_.resize(tjBufSize(p.width, p.height, TJSAMP_GRAY));
    }
    truth_.reserve(1 << 16);
}

SimCamera::~SimCamera() {
    if (tj_) tjDestroy(tj_);
}

int SimCamera::start() {
    if (p_.mjpeg && !tj_) {
        std::snprintf(error_, sizeof error_, "sim camera: TurboJPEG: %s", tjGetErrorStr());
        return -ENOMEM;
    }
    started_ = true;
    return 0;
}

int SimCamera::stop() {
    started_ = false;
    return 0;
}

void SimCamera::render(hal::TimeNs t) {
    // Sub-frames over the exposure, as many as the motion needs (about one
    // per pixel of travel), averaged: motion blur.
    const hal::TimeNs exp_ns = static_cast<hal::TimeNs>(p_.exposure_s * 1e9);
    const BodyState mid = world_.at(t);
    const double px_per_m = p_.geometry.fx / p_.geometry.height_m;
    const double travel_px = (std::fabs(mid.v) + std::fabs(mid.omega) * 0.5 * p_.width / px_per_m) *
                             p_.exposure_s * px_per_m;
    const int subs = std::clamp(static_cast<int>(std::ceil(travel_px)), 1, p_.max_blur_samples);
    const size_t n = grey_.size();
    std::fill(accum_.begin(), accum_.end(), 0.0f);
    for (int k = 0; k < subs; ++k) {
        const hal::TimeNs tk = subs == 1 ? t : t - exp_ns / 2 + exp_ns * (2 * k + 1) / (2 * subs);
        sample_floor(subs == 1 ? mid : world_.at(tk));
    }
    const double te = 1e-9 * static_cast<double>(t);
    float light = 1.0f, offset = 0.0f;
    light_at(1e-9 * static_cast<double>(t - first_), light, offset);
    const float exposure =
        static_cast<float>(
            (1.0 + p_.exposure_drift * std::sin(2 * M_PI * te / p_.exposure_period_s)) / subs) *
        light;
    // Contrast around mid-grey: the floor's 128 stays 128.
    const float contrast = static_cast<float>(p_.contrast);
    const float grey_mid = 128.0f * subs * (1.0f - contrast);
    // Noise: the sum of two uniforms (triangular, RMS p.noise), xorshift32.
    const float noise_scale = static_cast<float>(p_.noise * std::sqrt(6.0) / 4294967296.0);
    uint32_t r = rng_;
    for (size_t i = 0; i < n; ++i) {
        r ^= r << 13;
        r ^= r >> 17;
        r ^= r << 5;
        const uint32_t a = r;
        r ^= r << 13;
        r ^= r >> 17;
        r ^= r << 5;
        const float noise =
            (static_cast<float>(a) + static_cast<float>(r) - 4294967296.0f) * noise_scale * 0.5f;
        float g = (accum_[i] * contrast + grey_mid) * exposure * gain_[i] + offset + noise;
        if (!fixed_.empty()) g += fixed_[i];
        grey_[i] = static_cast<uint8_t>(std::clamp(std::lround(g), 0L, 255L));
    }
    rng_ = r;
    truth_.push_back(FrameTruth{t, mid.x, mid.y, mid.yaw});
}

void SimCamera::sample_floor(const BodyState& s) {
    const float c = static_cast<float>(std::cos(s.yaw)), sn = static_cast<float>(std::sin(s.yaw));
    const float x0 = static_cast<float>(s.x), y0 = static_cast<float>(s.y);
    const size_t n = accum_.size();
    if (relief_.flat()) {
        for (size_t i = 0; i < n; ++i) {
            const float bx = floor_x_[i], by = floor_y_[i];
            accum_[i] += floor_.at(x0 + c * bx - sn * by, y0 + sn * bx + c * by);
        }
        return;
    }
    // The ray meets a floor raised by h closer to the camera: the flat
    // floor's point, pulled towards the camera's nadir by (H - h) / H (one
    // fixed-point step: the height where the flat floor is hit).
    const float tx = static_cast<float>(p_.geometry.t_bc[0]),
                ty = static_cast<float>(p_.geometry.t_bc[1]);
    const float inv_h = static_cast<float>(1.0 / p_.geometry.height_m);
    for (size_t i = 0; i < n; ++i) {
        const float bx = floor_x_[i], by = floor_y_[i];
        const float h = relief_.height_at(x0 + c * bx - sn * by, y0 + sn * bx + c * by);
        const float k = 1.0f - h * inv_h;
        const float rx = tx + k * (bx - tx), ry = ty + k * (by - ty);
        accum_[i] += floor_.at(x0 + c * rx - sn * ry, y0 + sn * rx + c * ry);
    }
}

void SimCamera::light_at(double t_s, float& gain, float& offset) const {
    gain = static_cast<float>(p_.light);
    offset = 0.0f;
    if (p_.light_step_every_s <= 0.0 || t_s < p_.light_step_every_s) return;
    // Odd steps switch to the other light, even ones back.
    if (static_cast<int64_t>(t_s / p_.light_step_every_s) % 2 == 1) {
        gain *= static_cast<float>(p_.light_step_gain);
        offset = static_cast<float>(p_.light_step_offset);
    }
}

bool SimCamera::dropped() {
    if (p_.drop_rate <= 0.0) return false;
    drop_rng_ ^= drop_rng_ << 13;
    drop_rng_ ^= drop_rng_ >> 17;
    drop_rng_ ^= drop_rng_ << 5;
    return drop_rng_ < p_.drop_rate * 4294967296.0;
}

bool SimCamera::in_stall(hal::TimeNs t) const {
    if (p_.stall_every_s <= 0.0 || p_.stall_s <= 0.0) return false;
    const double s = 1e-9 * static_cast<double>(t - first_);
    if (s < p_.stall_every_s) return false;
    return std::fmod(s, p_.stall_every_s) < p_.stall_s;
}

int SimCamera::dequeue(hal::Frame& out, hal::TimeNs timeout) {
    if (!started_) return -ENODEV;
    hal::TimeNs now = clock_.now();
    if (next_ > now) {
        if (timeout <= 0) return -EAGAIN;
        clock_.sleep_until(std::min(next_, now + timeout));
        now = clock_.now();
        if (next_ > now) return -EAGAIN;
    }
    // Exposure centred on the frame time; frames missed (the clock jumped)
    // are dropped, as a real sensor would drop them.
    while (next_ + period_ <= now) {
        next_ += period_;
        ++sequence_;
    }
    // A stall swallows its frames (sequence numbers go on), up to now: the
    // rest of it on later calls, so no stall, however long, keeps this loop
    // (and the clock that the caller would advance) from returning.
    while (next_ <= now && in_stall(next_)) {
        next_ += period_;
        ++sequence_;
        ++stalled_;
    }
    if (in_stall(next_)) return -EAGAIN;
    while (dropped()) {  // a frame lost on the bus: the next one comes
        next_ += period_;
        ++sequence_;
        ++dropped_;
    }
    if (next_ > now) return -EAGAIN;
    const hal::TimeNs t = next_;
    next_ += period_;
    render(t);
    out.width = static_cast<uint16_t>(p_.width);
    out.height = static_cast<uint16_t>(p_.height);
    out.timestamp = t;
    out.sequence = sequence_++;
    out.buffer_index = 0;
    if (p_.mjpeg) {
        unsigned char* buf = jpeg_.data();
        unsigned long size = jpeg_.size();
        if (tjCompress2(tj_, grey_.data(), p_.width, 0, p_.height, TJPF_GRAY, &buf, &size,
                        TJSAMP_GRAY, p_.jpeg_quality, TJFLAG_NOREALLOC) != 0) {
            std::snprintf(error_, sizeof error_, "sim camera: %s", tjGetErrorStr2(tj_));
            return -EIO;
        }
        out.data = jpeg_.data();
        out.bytes = size;
        out.format = hal::PixelFormat::kMjpeg;
        out.stride = 0;
    } else {
        out.data = grey_.data();
        out.bytes = grey_.size();
        out.format = hal::PixelFormat::kGrey8;
        out.stride = static_cast<uint32_t>(p_.width);
    }
    return 0;
}

}  // namespace suelo::sim
