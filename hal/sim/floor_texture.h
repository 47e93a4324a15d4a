// The floor the simulated camera looks at. FloorTexture is the procedural
// one: smooth value noise in three octaves on a hashed lattice,
// deterministic, textured at every scale the tracker looks at, never
// periodic. FloorRaster is what the simulator samples per pixel: a square
// grey texture (that noise rasterized, or a PNG photograph), wrapping
// around at its edges, with bilinear interpolation.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace suelo::sim {

class FloorTexture {
  public:
    explicit FloorTexture(uint32_t seed = 1, double cell_m = 0.0004) : seed_(seed), cell_(cell_m) {}
    // Grey level 0..255 at floor point (X, Y), metres.
    double at(double X, double Y) const;

  private:
    double octave(double x, double y, uint32_t salt) const;
    uint32_t seed_;
    double cell_;
};

class FloorRaster {
  public:
    // size x size texels of texel_m each, rasterized from the noise.
    static FloorRaster procedural(const FloorTexture& tex, int size, double texel_m);
    // A grey (or colour, converted to luma) PNG as the floor, texel_m per
    // pixel; square images only. Empty raster and `error` set on failure.
    static FloorRaster from_png(const std::string& path, double texel_m, std::string& error);

    bool empty() const { return size_ == 0; }
    int size() const { return size_; }
    double texel_m() const { return texel_; }
    // Bilinear grey level at floor point (X, Y) in metres (wraps around).
    float at(float X, float Y) const;

  private:
    int size_ = 0;
    int mask_ = 0;  // size is a power of two
    double texel_ = 0;
    float inv_texel_ = 0;
    std::vector<uint8_t> texels_;
};

}  // namespace suelo::sim
