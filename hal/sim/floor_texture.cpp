#include "hal/sim/floor_texture.h"

#include <png.h>

#include <cmath>
#include <cstdio>

namespace suelo::sim {
namespace {

uint32_t hash(int32_t x, int32_t y, uint32_t s) {
    uint32_t h = static_cast<uint32_t>(x) * 0x8da6b343u ^ static_cast<uint32_t>(y) * 0xd8163841u ^
                 s * 0xcb1ab31fu;
    h ^= h >> 13;
    h *= 0x5bd1e995u;
    h ^= h >> 15;
    return h;
}

double smooth(double t) {
    return t * t * (3.0 - 2.0 * t);
}

}  // namespace

double FloorTexture::octave(double x, double y, uint32_t salt) const {
    const double fx = std::floor(x), fy = std::floor(y);
    const int32_t ix = static_cast<int32_t>(fx), iy = static_cast<int32_t>(fy);
    const double tx = smooth(x - fx), ty = smooth(y - fy);
    auto v = [&](int32_t a, int32_t b) { return (hash(a, b, seed_ + salt) & 0xffff) / 65535.0; };
    const double a = v(ix, iy) + (v(ix + 1, iy) - v(ix, iy)) * tx;
    const double b = v(ix, iy + 1) + (v(ix + 1, iy + 1) - v(ix, iy + 1)) * tx;
    return a + (b - a) * ty;
}

double FloorTexture::at(double X, double Y) const {
    const double x = X / cell_, y = Y / cell_;
    const double n = 0.5 * octave(x, y, 0) + 0.3 * octave(x / 2.3, y / 2.3, 7) +
                     0.2 * octave(x / 5.9, y / 5.9, 13);
    return 255.0 * n;
}

double MarbleTexture::turbulence(double X, double Y) const {
    // make_dataset.py: normal(0, 1) cells of 2048 / 2^(o+1) texels of 0.1 mm,
    // weighted 1 / o. Value noise in [0, 1] has a standard deviation of
    // about 0.29 (smoothstep-blended uniform nodes): scaled to 1.
    double t = 0;
    for (int o = 1; o <= 6; ++o) {
        const double cell = 0.2048 / (1 << (o + 1));
        t += (noise_.octave(X / cell, Y / cell, 17u * o) - 0.5) * 3.4 / o;
    }
    return t;
}

double MarbleTexture::at(double X, double Y) const {
    const double turb = turbulence(X, Y);
    // |sin| is zero every pi: a vein every spacing_ along (1, 0.6).
    const double phase = M_PI * (X + 0.6 * Y) / (std::hypot(1.0, 0.6) * spacing_) + 1.2 * turb;
    const double veins = std::pow(std::fabs(std::sin(phase)), 0.2);
    return 210.0 - depth_ * (1.0 - veins) + 4.0 * turb;
}

namespace {

template <typename Texture>
void rasterize(const Texture& tex, int size, double texel_m, std::vector<uint8_t>& texels) {
    texels.resize(static_cast<size_t>(size) * size);
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x)
            texels[static_cast<size_t>(y) * size + x] = static_cast<uint8_t>(
                std::lround(std::fmin(255.0, std::fmax(0.0, tex.at(x * texel_m, y * texel_m)))));
}

}  // namespace

template <typename Texture>
FloorRaster FloorRaster::sampled(const Texture& tex, int size, double texel_m) {
    FloorRaster r;
    if (size <= 0 || (size & (size - 1)) != 0) return r;  // power of two only
    r.size_ = size;
    r.mask_ = size - 1;
    r.texel_ = texel_m;
    r.inv_texel_ = static_cast<float>(1.0 / texel_m);
    rasterize(tex, size, texel_m, r.texels_);
    return r;
}

FloorRaster FloorRaster::procedural(const MarbleTexture& tex, int size, double texel_m) {
    return sampled(tex, size, texel_m);
}

FloorRaster FloorRaster::procedural(const FloorTexture& tex, int size, double texel_m) {
    return sampled(tex, size, texel_m);
}

FloorRaster FloorRaster::with_joints(int period, int width, double darkness) const {
    FloorRaster r = *this;
    if (period <= 0 || width <= 0) return r;
    const float keep = static_cast<float>(1.0 - darkness);
    for (int y = 0; y < size_; ++y)
        for (int x = 0; x < size_; ++x) {
            if (x % period >= width && y % period >= width) continue;
            uint8_t& t = r.texels_[static_cast<size_t>(y) * size_ + x];
            t = static_cast<uint8_t>(std::lround(t * keep));
        }
    return r;
}

FloorRaster FloorRaster::from_png(const std::string& path, double texel_m, std::string& error) {
    FloorRaster r;
    png_image img{};
    img.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_file(&img, path.c_str())) {
        error = path + ": " + img.message;
        return r;
    }
    if (img.width != img.height || img.width < 256 || (img.width & (img.width - 1)) != 0) {
        error = path +
                ": the floor texture must be square with a power-of-two side >= 256 (it is " +
                std::to_string(img.width) + "x" + std::to_string(img.height) + ")";
        png_image_free(&img);
        return r;
    }
    img.format = PNG_FORMAT_GRAY;
    std::vector<uint8_t> px(PNG_IMAGE_SIZE(img));
    if (!png_image_finish_read(&img, nullptr, px.data(), 0, nullptr)) {
        error = path + ": " + img.message;
        png_image_free(&img);
        return r;
    }
    r.size_ = static_cast<int>(img.width);
    r.mask_ = r.size_ - 1;
    r.texel_ = texel_m;
    r.inv_texel_ = static_cast<float>(1.0 / texel_m);
    r.texels_ = std::move(px);
    return r;
}

float FloorRaster::at(float X, float Y) const {
    const float fx = X * inv_texel_, fy = Y * inv_texel_;
    const float x0 = std::floor(fx), y0 = std::floor(fy);
    const float tx = fx - x0, ty = fy - y0;
    const int ix = static_cast<int>(x0) & mask_, iy = static_cast<int>(y0) & mask_;
    const int ix1 = (ix + 1) & mask_, iy1 = (iy + 1) & mask_;
    const uint8_t* r0 = texels_.data() + static_cast<size_t>(iy) * size_;
    const uint8_t* r1 = texels_.data() + static_cast<size_t>(iy1) * size_;
    const float a = r0[ix] + (r0[ix1] - r0[ix]) * tx;
    const float b = r1[ix] + (r1[ix1] - r1[ix]) * tx;
    return a + (b - a) * ty;
}

FloorRaster FloorRaster::tiled(int period) const {
    FloorRaster r = *this;
    if (period <= 0 || period >= size_) return r;
    for (int y = 0; y < size_; ++y)
        for (int x = 0; x < size_; ++x)
            r.texels_[static_cast<size_t>(y) * size_ + x] =
                texels_[static_cast<size_t>(y % period) * size_ + x % period];
    return r;
}

FloorRelief::FloorRelief(uint32_t seed, double amplitude_m, double wavelength_m)
    : seed_(seed),
      amplitude_(static_cast<float>(amplitude_m)),
      inv_cell_(wavelength_m > 0 ? static_cast<float>(2.0 / wavelength_m) : 0.0f) {
    if (inv_cell_ == 0.0f) amplitude_ = 0.0f;
}

float FloorRelief::height_at(float X, float Y) const {
    if (flat()) return 0.0f;
    const float x = X * inv_cell_, y = Y * inv_cell_;
    const float fx = std::floor(x), fy = std::floor(y);
    const int32_t ix = static_cast<int32_t>(fx), iy = static_cast<int32_t>(fy);
    const float tx = static_cast<float>(smooth(x - fx)), ty = static_cast<float>(smooth(y - fy));
    // Node heights uniform in [-1, 1].
    auto v = [&](int32_t a, int32_t b) {
        return static_cast<float>(hash(a, b, seed_ ^ 0x5eedu) & 0xffff) / 32767.5f - 1.0f;
    };
    const float a = v(ix, iy) + (v(ix + 1, iy) - v(ix, iy)) * tx;
    const float b = v(ix, iy + 1) + (v(ix + 1, iy + 1) - v(ix, iy + 1)) * tx;
    return amplitude_ * (a + (b - a) * ty);
}

}  // namespace suelo::sim
