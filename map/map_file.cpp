#include "map/map_file.h"

#include "base/durable_file.h"
#include "base/input_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>

namespace suelo::map {
namespace {

constexpr char kMagic[8] = {'S', 'U', 'E', 'L', 'O', 'M', 'A', 'P'};
constexpr uint32_t kMaxKeyframes = 1u << 20;
constexpr size_t kHeaderBytes = 8 + 4 + 4 + 3 * 8 + 4;  // magic .. keyframe count
constexpr size_t kMaxCells = 128;
constexpr uint8_t kRepetitive = 1, kDescribed = 2;  // the flags' bits
// Per keyframe beyond its floor: t_ns, the pose; from version 3 the flags
// and the descriptor.
constexpr size_t kKeyframeFixed = 32, kKeyframeFacts = 1 + kDescriptorBytes;
// A keyframe pose beyond this (m, rad) is no robot's: refused (it would
// also overflow the map's integer spatial index).
constexpr double kMaxPositionM = 1e6, kMaxYawRad = 1e9;

// Appends little-endian values.
struct Writer {
    std::vector<uint8_t> bytes;
    void raw(const void* p, size_t n) {
        const uint8_t* b = static_cast<const uint8_t*>(p);
        bytes.insert(bytes.end(), b, b + n);
    }
    void u32(uint32_t v) {
        for (int i = 0; i < 4; ++i)
            bytes.push_back(static_cast<uint8_t>(v >> (8 * i)));
    }
    void u64(uint64_t v) {
        for (int i = 0; i < 8; ++i)
            bytes.push_back(static_cast<uint8_t>(v >> (8 * i)));
    }
    void f64(double v) {
        uint64_t u;
        std::memcpy(&u, &v, 8);
        u64(u);
    }
};

// Reads them back; `ok` false once past the end.
struct Reader {
    const uint8_t* p;
    size_t left;
    bool ok = true;
    bool raw(void* out, size_t n) {
        if (n > left) return ok = false;
        std::memcpy(out, p, n);
        p += n;
        left -= n;
        return true;
    }
    uint64_t le(int n) {
        uint8_t b[8] = {0};
        if (!raw(b, static_cast<size_t>(n))) return 0;
        uint64_t v = 0;
        for (int i = n - 1; i >= 0; --i)
            v = (v << 8) | b[i];
        return v;
    }
    uint32_t u32() { return static_cast<uint32_t>(le(4)); }
    int64_t i64() { return static_cast<int64_t>(le(8)); }
    double f64() {
        const uint64_t u = le(8);
        double v;
        std::memcpy(&v, &u, 8);
        return v;
    }
};

uint32_t crc_of(const uint8_t* p, size_t n) {
    return static_cast<uint32_t>(crc32(crc32(0L, Z_NULL, 0), p, static_cast<uInt>(n)));
}

// A floor map's bytes, through the one reader of outside files: a regular
// file of at most max_bytes, never a FIFO, a device (/dev/zero would be
// read forever) or a directory, never more than a map can be.
bool read_file(const std::string& path, uint64_t max_bytes, std::vector<uint8_t>& out,
               std::string& error) {
    InputFile in;
    if (!in.open(path, InputKind::kFloorMap, max_bytes)) return error = in.error(), false;
    out.resize(static_cast<size_t>(in.size()));
    size_t done = 0;
    ptrdiff_t n = 0;
    while (done < out.size() && (n = in.read(out.data() + done, out.size() - done)) > 0)
        done += static_cast<size_t>(n);
    if (n < 0) return error = in.error(), false;
    out.resize(done);  // shrunk while read: the checksum refuses it
    return true;
}

// The header after the magic; false with the reason.
bool read_header(Reader& r, SavedMap& m, uint32_t& version, uint32_t& count, uint32_t max_keyframes,
                 std::string& why) {
    version = r.u32();
    if (r.ok && (version < kMapFileOldestVersion || version > kMapFileVersion)) {
        why = "map file version " + std::to_string(version) + ", this suelo reads versions " +
              std::to_string(kMapFileOldestVersion) + " to " + std::to_string(kMapFileVersion);
        return false;
    }
    m.grid.cells = static_cast<int>(r.u32());
    m.grid.resolution_m = r.f64();
    m.grid.centre_x = r.f64();
    m.grid.centre_y = r.f64();
    count = r.u32();
    if (!r.ok) return why = "truncated header", false;
    if (m.grid.cells < 8 || m.grid.cells > 128 || !(m.grid.resolution_m > 0) ||
        !std::isfinite(m.grid.resolution_m) || !std::isfinite(m.grid.centre_x) ||
        !std::isfinite(m.grid.centre_y))
        return why = "implausible floor grid", false;
    if (count > kMaxKeyframes) return why = "implausible keyframe count", false;
    if (count > max_keyframes)
        return why = std::to_string(count) + " keyframes, more than the " +
                     std::to_string(max_keyframes) + " allowed",
               false;
    return true;
}

// Version 3's flags and descriptor; false on a flag this suelo does not
// know or a component beyond kDescriptorMax.
bool read_facts(Reader& r, SavedKeyframe& k) {
    uint8_t flags = 0;
    r.raw(&flags, 1);
    r.raw(k.descriptor.data(), k.descriptor.size());
    k.repetitive = (flags & kRepetitive) != 0;
    k.described = (flags & kDescribed) != 0;
    bool zero = true;
    for (const int8_t v : k.descriptor) {
        if (v < -kDescriptorMax || v > kDescriptorMax) return false;
        zero = zero && v == 0;
    }
    // Not described (an older map saved again): nothing else said.
    if (!k.described && (k.repetitive || !zero)) return false;
    return (flags & ~(kRepetitive | kDescribed)) == 0;
}

// One keyframe; false with the reason. `grey`: version 1's scratch.
bool read_keyframe(Reader& r, uint32_t version, size_t cells, FloorImage& grey, SavedKeyframe& k,
                   std::string& why) {
    k.t_ns = r.i64();
    k.pose = Se2{r.f64(), r.f64(), r.f64()};
    if (version == 1) {  // grey levels: packed as the map keeps them
        grey.pixels.resize(cells);
        r.raw(grey.pixels.data(), cells);
        pack_floor(grey, k.image);
    } else {
        r.raw(&k.image.lo, 1);
        r.raw(&k.image.hi, 1);
        k.image.codes.resize((cells + 1) / 2);
        r.raw(k.image.codes.data(), k.image.codes.size());
        if (k.image.lo >= k.image.hi) return why = "a keyframe's grey range is empty", false;
    }
    if (version >= 3 && !read_facts(r, k))
        return why = "a keyframe's flags or descriptor out of range", false;
    if (!std::isfinite(k.pose.x) || !std::isfinite(k.pose.y) || !std::isfinite(k.pose.yaw))
        return why = "a keyframe pose is not finite", false;
    if (std::fabs(k.pose.x) > kMaxPositionM || std::fabs(k.pose.y) > kMaxPositionM ||
        std::fabs(k.pose.yaw) > kMaxYawRad)
        return why = "a keyframe pose is implausible (beyond 1000 km or 1e9 rad)", false;
    return true;
}

}  // namespace

int save_map(const std::string& path, const SavedMap& map, std::string& error) {
    Writer w;
    w.raw(kMagic, sizeof kMagic);
    w.u32(kMapFileVersion);
    w.u32(static_cast<uint32_t>(map.grid.cells));
    w.f64(map.grid.resolution_m);
    w.f64(map.grid.centre_x);
    w.f64(map.grid.centre_y);
    w.u32(static_cast<uint32_t>(map.keyframes.size()));
    for (const SavedKeyframe& k : map.keyframes) {
        w.u64(static_cast<uint64_t>(k.t_ns));
        w.f64(k.pose.x);
        w.f64(k.pose.y);
        w.f64(k.pose.yaw);
        w.raw(&k.image.lo, 1);
        w.raw(&k.image.hi, 1);
        w.raw(k.image.codes.data(), k.image.codes.size());
        const uint8_t flags = k.described ? (kDescribed | (k.repetitive ? kRepetitive : 0)) : 0;
        w.raw(&flags, 1);
        const FloorDescriptor none{};
        w.raw(k.described ? k.descriptor.data() : none.data(), none.size());
    }
    w.u32(crc_of(w.bytes.data(), w.bytes.size()));
    // Written to a temporary, flushed and renamed: a crash or a power cut
    // leaves the old map whole.
    return write_file_durably(path, w.bytes.data(), w.bytes.size(), error) ? 0 : -1;
}

int check_map_writable(const std::string& path, std::string& error) {
    return check_output_path(path, error) ? 0 : -1;
}

int load_map(const std::string& path, SavedMap& map, std::string& error, uint32_t max_keyframes) {
    max_keyframes = std::min(max_keyframes, kMaxKeyframes);
    // 64-bit: 2^20 keyframes of 128^2 cells overflow a 32-bit size_t.
    const uint64_t max_bytes =
        kHeaderBytes + 4 + uint64_t{max_keyframes} * (kKeyframeFixed + kMaxCells * kMaxCells);
    std::vector<uint8_t> bytes;
    if (!read_file(path, max_bytes, bytes, error)) return -1;
    auto fail = [&](const std::string& why) {
        error = path + ": not a usable floor map (" + why + ")";
        return -1;
    };
    if (bytes.size() < sizeof kMagic || std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0)
        return fail("no SUELOMAP header");
    if (bytes.size() < kHeaderBytes + 4) return fail("truncated");
    const size_t body = bytes.size() - 4;
    Reader tail{bytes.data() + body, 4};
    if (tail.u32() != crc_of(bytes.data(), body))
        return fail("checksum mismatch: corrupt or truncated");
    Reader r{bytes.data() + sizeof kMagic, body - sizeof kMagic};
    uint32_t version = 0, count = 0;
    std::string why;
    SavedMap m;
    if (!read_header(r, m, version, count, max_keyframes, why)) return fail(why);
    const size_t cells = static_cast<size_t>(m.grid.cells) * m.grid.cells;
    const size_t image = version == 1 ? cells : 2 + (cells + 1) / 2;
    const size_t facts = version >= 3 ? kKeyframeFacts : 0;
    if (static_cast<uint64_t>(r.left) !=
        static_cast<uint64_t>(count) * (kKeyframeFixed + image + facts))
        return fail("size does not match its keyframe count");
    m.keyframes.resize(count);
    FloorImage grey;
    for (SavedKeyframe& k : m.keyframes)
        if (!read_keyframe(r, version, cells, grey, k, why)) return fail(why);
    map = std::move(m);
    return 0;
}

std::string grid_mismatch(const FloorGrid& a, const FloorGrid& b) {
    char buf[400];
    if (a.cells != b.cells || std::fabs(a.resolution_m - b.resolution_m) > 1e-9 ||
        std::fabs(a.centre_x - b.centre_x) > 1e-6 || std::fabs(a.centre_y - b.centre_y) > 1e-6) {
        std::snprintf(buf, sizeof buf,
                      "the map's floor grid (%d cells of %.9g mm about %.9g, %.9g mm) is not "
                      "this camera's (%d cells of %.9g mm about %.9g, %.9g mm): it was made "
                      "with another camera geometry",
                      a.cells, 1e3 * a.resolution_m, 1e3 * a.centre_x, 1e3 * a.centre_y, b.cells,
                      1e3 * b.resolution_m, 1e3 * b.centre_x, 1e3 * b.centre_y);
        return buf;
    }
    return "";
}

}  // namespace suelo::map
