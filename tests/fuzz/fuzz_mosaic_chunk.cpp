// The floor mosaic's placement chunk (station/mosaic_file.h,
// parse_mosaic_placement()): the JSON text of a PNG's "suelo-mosaic" chunk
// for an image of the size in the input's first four bytes (two
// big-endian 16-bit numbers), the rest the chunk's text. The file target
// (fuzz_mosaic_file) spends most inputs in libpng; this one spends them
// all on the JSON.
// Checks: nothing throws; a refusal says why; an accepted placement has
// m_per_px within 1e-6..1 m, a corner within 10 km, the image's width and
// height, and its /mosaic.json reads back as the same five numbers.
#include <nlohmann/json.hpp>

#include <cmath>
#include <string>

#include "station/mosaic_file.h"
#include "tests/fuzz/fuzz_support.h"

using namespace suelo;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size < 4) return 0;
    const uint32_t w = static_cast<uint32_t>(data[0] << 8 | data[1]);
    const uint32_t h = static_cast<uint32_t>(data[2] << 8 | data[3]);
    const std::string text(reinterpret_cast<const char*>(data) + 4, size - 4);
    station::MosaicPlacement p;
    std::string why;
    if (!station::parse_mosaic_placement(text, w, h, p, why)) {
        FUZZ_CHECK(!why.empty());
        return 0;
    }
    FUZZ_CHECK(p.width == w && p.height == h);
    FUZZ_CHECK(p.m_per_px >= station::kMinMPerPx && p.m_per_px <= station::kMaxMPerPx);
    FUZZ_CHECK(std::fabs(p.top_x_m) <= station::kMaxMosaicOffsetM);
    FUZZ_CHECK(std::fabs(p.left_y_m) <= station::kMaxMosaicOffsetM);
    const nlohmann::json j = nlohmann::json::parse(station::placement_json(p), nullptr, false);
    FUZZ_CHECK(j.is_object() && j.size() == 5);
    FUZZ_CHECK(j["top_x_m"].get<double>() == p.top_x_m &&
               j["left_y_m"].get<double>() == p.left_y_m);
    FUZZ_CHECK(j["m_per_px"].get<double>() == p.m_per_px);
    FUZZ_CHECK(j["width"].get<uint32_t>() == w && j["height"].get<uint32_t>() == h);
    return 0;
}
