// The floor map file (map/map_file.h, `--map FILE`), read by load_map()
// from a file the target writes. Half the inputs get the SUELOMAP magic
// and a CRC-32 made to match, so the fuzzer reaches the header and the
// keyframe checks behind the checksum it cannot guess.
// Checks: a map loaded has a plausible grid, images of its cell count,
// finite poses and descriptors in range (none, and no flag, on a keyframe
// not described), and saving it writes back a version 3 input byte for
// byte (the format has one spelling); a refused one says why, naming the
// file.
#include <zlib.h>

#include <cmath>
#include <string>
#include <vector>

#include "map/map_file.h"
#include "tests/fuzz/fuzz_support.h"

using namespace suelo;

namespace {

std::vector<uint8_t> read_all(const std::string& path) {
    std::vector<uint8_t> out;
    FILE* f = std::fopen(path.c_str(), "rb");
    FUZZ_CHECK(f != nullptr);
    uint8_t buf[4096];
    size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, f)) > 0)
        out.insert(out.end(), buf, buf + n);
    std::fclose(f);
    return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    std::vector<uint8_t> bytes(data, data + size);
    if (size >= 16 && (data[0] & 1)) {
        std::memcpy(bytes.data(), "SUELOMAP", 8);
        const size_t body = bytes.size() - 4;
        const uint32_t crc = static_cast<uint32_t>(
            crc32(crc32(0L, Z_NULL, 0), bytes.data(), static_cast<uInt>(body)));
        for (int i = 0; i < 4; ++i)
            bytes[body + i] = static_cast<uint8_t>(crc >> (8 * i));
    }
    const std::string& path = fuzz::scratch_file("map");
    fuzz::write_file(path, bytes.data(), bytes.size());
    map::SavedMap m;
    std::string error;
    if (map::load_map(path, m, error) != 0) {
        FUZZ_CHECK(error.rfind(path, 0) == 0 && error.size() > path.size() + 2);
        return 0;
    }
    FUZZ_CHECK(m.grid.cells >= 8 && m.grid.cells <= 128);
    FUZZ_CHECK(m.grid.resolution_m > 0 && std::isfinite(m.grid.resolution_m));
    for (const map::SavedKeyframe& k : m.keyframes) {
        FUZZ_CHECK(k.image.codes.size() ==
                   (static_cast<size_t>(m.grid.cells) * m.grid.cells + 1) / 2);
        FUZZ_CHECK(k.image.lo < k.image.hi);
        FUZZ_CHECK(std::isfinite(k.pose.x) && std::isfinite(k.pose.y) && std::isfinite(k.pose.yaw));
        for (const int8_t v : k.descriptor)
            FUZZ_CHECK(v >= -map::kDescriptorMax && v <= map::kDescriptorMax &&
                       (k.described || v == 0));
        FUZZ_CHECK(k.described || !k.repetitive);
    }
    const std::string again = path + ".saved";
    FUZZ_CHECK(map::save_map(again, m, error) == 0);
    // A version 3 file saves back byte for byte; versions 1 and 2 as version 3.
    if (bytes[8] == map::kMapFileVersion) FUZZ_CHECK(read_all(again) == bytes);
    std::remove(again.c_str());
    return 0;
}
