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

    // One octave of value noise in [0, 1] at lattice point (x, y) (cells of 1).
    double octave(double x, double y, uint32_t salt) const;

  private:
    uint32_t seed_;
    double cell_;
};

// Polished stone: faint veins on a pale ground, as make_dataset.py's
// texture="marble" makes it (turbulence marble): bands |sin|^0.2 across the
// direction (1, 0.6), vein_spacing_m apart, bent by six octaves of value
// noise (cells of 51 mm down to 1.6 mm), a vein vein_depth grey levels
// darker than the 210 ground, and the same noise as a faint mottle of a
// few grey levels. Deterministic.
class MarbleTexture {
  public:
    MarbleTexture(uint32_t seed, double vein_spacing_m, double vein_depth)
        : noise_(seed, 1.0), spacing_(vein_spacing_m), depth_(vein_depth) {}
    double at(double X, double Y) const;  // grey level at floor point (X, Y), metres

  private:
    double turbulence(double X, double Y) const;  // about +-2
    FloorTexture noise_;  // its octaves, on a lattice of 1 m cells scaled per octave
    double spacing_, depth_;
};

class FloorRaster {
  public:
    // size x size texels of texel_m each, rasterized from the noise.
    static FloorRaster procedural(const FloorTexture& tex, int size, double texel_m);
    static FloorRaster procedural(const MarbleTexture& tex, int size, double texel_m);
    // A grey (or colour, converted to luma) PNG as the floor, texel_m per
    // pixel; square images only. Empty raster and `error` set on failure.
    static FloorRaster from_png(const std::string& path, double texel_m, std::string& error);

    bool empty() const { return size_ == 0; }
    int size() const { return size_; }
    double texel_m() const { return texel_; }
    // Bilinear grey level at floor point (X, Y) in metres (wraps around).
    float at(float X, float Y) const;
    // The same floor laid as tiles: the top-left period x period texels
    // repeated without mirroring (laminate, tiles, a woven carpet's period).
    // The raster's own wrap leaves one seam when period does not divide its
    // size. period >= size: unchanged.
    FloorRaster tiled(int period) const;
    // Tile joints: lines width texels wide every period texels along both
    // axes (from texel 0), darkened by darkness (0..1), on the floor as it
    // is. Like tiled(), a period that does not divide the size leaves one
    // seam at the raster's wrap.
    FloorRaster with_joints(int period, int width, double darkness) const;

  private:
    // Either procedural texture, sampled into a raster (or an empty one for
    // a size that is no power of two).
    template <typename Texture>
    static FloorRaster sampled(const Texture& tex, int size, double texel_m);

    int size_ = 0;
    int mask_ = 0;  // size is a power of two
    double texel_ = 0;
    float inv_texel_ = 0;
    std::vector<uint8_t> texels_;
};

// Floor relief: smooth random bumps of at most +-amplitude, a bump and a dip
// per wavelength (value noise on a lattice of wavelength / 2 with smoothstep
// between the nodes). A bump brings the floor closer to the camera: each
// patch sees its own scale (+-3 % for +-1.5 mm at 55 mm). Deterministic.
class FloorRelief {
  public:
    FloorRelief() = default;  // a flat floor
    FloorRelief(uint32_t seed, double amplitude_m, double wavelength_m);
    bool flat() const { return amplitude_ == 0.0f; }
    // Height of the floor above its plane at (X, Y), metres.
    float height_at(float X, float Y) const;

  private:
    uint32_t seed_ = 0;
    float amplitude_ = 0.0f;
    float inv_cell_ = 0.0f;
};

}  // namespace suelo::sim
