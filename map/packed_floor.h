// A keyframe's floor as the map keeps it and stores it: half the bytes of
// the grey levels the sampler makes (map/floor_image.h). Pure computation.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "map/floor_image.h"

namespace suelo::map {

// A keyframe's floor as the map keeps it: 4 bits a cell, two cells a byte
// (half the memory). Code 0 is a masked cell; codes 1..15 span the image's
// mean +- 2 standard deviations (lo .. hi grey), beyond it clamped. The
// matcher normalizes intensities, and 15 levels over 4 deviations add a
// quantization noise of 0.08 deviations: the ZNCC of a floor with itself
// stays above 0.99.
struct PackedFloor {
    uint8_t lo = 0, hi = 0;
    std::vector<uint8_t> codes;  // (cells^2 + 1) / 2 bytes, the even cell in the low nibble
    size_t bytes() const { return codes.size() + 2; }
};
void pack_floor(const FloorImage& img, PackedFloor& out);
// out.pixels must hold the cells of `in`; kMaskedCell where it was masked.
void unpack_floor(const PackedFloor& in, FloorImage& out);

}  // namespace suelo::map
