// The floor mosaic the station serves (station/mosaic_file.h, `suelo station
// --mosaic FILE`): a PNG whose "suelo-mosaic" tEXt chunk holds its
// placement as JSON, read by load_mosaic_file() from a file the target
// writes. The input's first 33 bytes are made a PNG signature and IHDR
// chunk of the size its placement claims when it has one, so the fuzzer
// reaches the chunk walk and the JSON checks.
// Checks: a file loaded is served byte for byte, and its placement is a JSON
// object with the five numbers, m_per_px above 0, width and height those of
// its IHDR; a refused one says why, naming the file.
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

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    std::string bytes(reinterpret_cast<const char*>(data), size);
    // Half the inputs as they are (the signature check); half made PNGs.
    if (size >= 33 && (data[0] & 1)) {
        static const char kHead[16] = {'\x89', 'P', 'N', 'G', '\r', '\n', '\x1a', '\n',
                                       0,      0,   0,   13,  'I',  'H',  'D',    'R'};
        bytes.replace(0, 16, kHead, 16);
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
    const nlohmann::json j = nlohmann::json::parse(m.placement, nullptr, false);
    FUZZ_CHECK(j.is_object());
    for (const char* key : {"top_x_m", "left_y_m", "m_per_px", "width", "height"})
        FUZZ_CHECK(j.contains(key) && j[key].is_number());
    FUZZ_CHECK(j["m_per_px"].get<double>() > 0);
    FUZZ_CHECK(j["width"].get<double>() == big_endian(bytes, 16));
    FUZZ_CHECK(j["height"].get<double>() == big_endian(bytes, 20));
    return 0;
}
