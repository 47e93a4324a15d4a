#include "map/packed_floor.h"

#include <algorithm>
#include <cmath>

namespace suelo::map {

namespace {

constexpr int kLevels = 15;  // codes 1..15; 0 masked

}  // namespace

void pack_floor(const FloorImage& img, PackedFloor& out) {
    double n = 0, sum = 0, sq = 0;
    for (const uint8_t v : img.pixels)
        if (v != kMaskedCell) n += 1, sum += v, sq += static_cast<double>(v) * v;
    const double mean = n > 0 ? sum / n : 128, var = n > 0 ? sq / n - mean * mean : 0;
    const double spread = 2 * std::sqrt(std::max(var, 1.0));
    out.lo = static_cast<uint8_t>(std::clamp(std::lround(mean - spread), 1L, 254L));
    out.hi = static_cast<uint8_t>(std::clamp(std::lround(mean + spread), out.lo + 1L, 255L));
    const double scale = (kLevels - 1) / static_cast<double>(out.hi - out.lo);
    out.codes.assign((img.pixels.size() + 1) / 2, 0);
    for (size_t i = 0; i < img.pixels.size(); ++i) {
        const uint8_t v = img.pixels[i];
        const long q =
            v == kMaskedCell ? 0 : 1 + std::clamp(std::lround((v - out.lo) * scale), 0L, 14L);
        out.codes[i / 2] |= static_cast<uint8_t>(q << (4 * (i % 2)));
    }
}

void unpack_floor(const PackedFloor& in, FloorImage& out) {
    const double step = (in.hi - in.lo) / static_cast<double>(kLevels - 1);
    uint8_t grey[16];
    grey[0] = kMaskedCell;
    for (int q = 1; q < 16; ++q)
        grey[q] = static_cast<uint8_t>(std::clamp(std::lround(in.lo + (q - 1) * step), 1L, 255L));
    const size_t n = std::min(out.pixels.size(), 2 * in.codes.size());
    for (size_t i = 0; i < n; ++i)
        out.pixels[i] = grey[(in.codes[i / 2] >> (4 * (i % 2))) & 15];
}

}  // namespace suelo::map
