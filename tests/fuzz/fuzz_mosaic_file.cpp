// The floor mosaic the station serves (station/mosaic_file.h, `suelo station
// --mosaic FILE`): a PNG whose "suelo-mosaic" text chunk holds its
// placement as JSON, read by load_mosaic_file() from a file the target
// writes, the PNG decoded whole by libpng. Half the inputs are made PNGs
// first: a signature and an IHDR chunk header in the first 16 bytes, and
// every chunk's CRC made right, so the fuzzer gets past libpng's checks to
// the sizes, the image data, the chunk and the JSON.
// Checks: a file loaded is served byte for byte, is 1..16384 px a side,
// and its placement is a JSON object of the five numbers, m_per_px within
// 1e-6..1 m, width and height those of its IHDR; a refused one says why,
// naming the file.
#include <zlib.h>

#include <nlohmann/json.hpp>

#include <string>

#include "station/mosaic_file.h"
#include "tests/fuzz/fuzz_support.h"

using namespace suelo;

namespace {

uint32_t big_endian(const std::string& s, size_t at) {
    const auto b = [&](size_t i) { return static_cast<uint32_t>(static_cast<uint8_t>(s[at + i])); };
    return b(0) << 24 | b(1) << 16 | b(2) << 8 | b(3);
}

// Rewrites the CRC of every chunk that has all its bytes.
void fix_crcs(std::string& png) {
    for (size_t at = 8; at + 12 <= png.size();) {
        const size_t len = big_endian(png, at);
        if (len > png.size() - at - 12) return;
        const uint32_t crc = static_cast<uint32_t>(crc32(
            0, reinterpret_cast<const Bytef*>(png.data() + at + 4), static_cast<uInt>(len + 4)));
        for (int i = 0; i < 4; ++i)
            png[at + 8 + len + i] = static_cast<char>(crc >> (24 - 8 * i));
        at += 12 + len;
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    std::string bytes(reinterpret_cast<const char*>(data), size);
    // Half the inputs as they are (the signature and CRC checks); half made PNGs.
    if (size >= 33 && (data[0] & 1)) {
        static const char kHead[16] = {'\x89', 'P', 'N', 'G', '\r', '\n', '\x1a', '\n',
                                       0,      0,   0,   13,  'I',  'H',  'D',    'R'};
        bytes.replace(0, 16, kHead, 16);
        fix_crcs(bytes);
    }
    const std::string& path = fuzz::scratch_file("mosaic");
    fuzz::write_file(path, reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
    station::MosaicFile m;
    std::string error;
    if (!station::load_mosaic_file(path, m, error)) {
        FUZZ_CHECK(error.rfind(path, 0) == 0 && error.size() > path.size() + 2);
        return 0;
    }
    FUZZ_CHECK(m.png == bytes);
    const uint32_t w = big_endian(bytes, 16), h = big_endian(bytes, 20);
    FUZZ_CHECK(w >= 1 && w <= station::kMaxMosaicSide && h >= 1 && h <= station::kMaxMosaicSide);
    const nlohmann::json j = nlohmann::json::parse(m.placement, nullptr, false);
    FUZZ_CHECK(j.is_object() && j.size() == 5);
    for (const char* key : {"top_x_m", "left_y_m", "m_per_px", "width", "height"})
        FUZZ_CHECK(j.contains(key) && j[key].is_number());
    const double m_per_px = j["m_per_px"].get<double>();
    FUZZ_CHECK(m_per_px >= station::kMinMPerPx && m_per_px <= station::kMaxMPerPx);
    FUZZ_CHECK(j["width"].get<double>() == w);
    FUZZ_CHECK(j["height"].get<double>() == h);
    return 0;
}
