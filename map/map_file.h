// The floor map on disk (`suelo map --out`, `suelo run --map-out`, loaded
// by `--map`): the keyframes at their optimized poses, versioned and
// checksummed so that a truncated, corrupt or foreign file is refused with
// the reason, never half-loaded; written to a new temporary (never through
// a symlink), flushed, and renamed over the old. Little-endian, in order:
//   "SUELOMAP"  magic, 8 bytes
//   u32 version (3), u32 cells, f64 resolution_m, f64 centre_x, f64 centre_y
//   u32 keyframes, then per keyframe: i64 t_ns, f64 x, f64 y, f64 yaw,
//       u8 lo, u8 hi (lo < hi), (cells * cells + 1) / 2 bytes of 4-bit
//       codes (map/packed_floor.h PackedFloor: the floor as the map keeps it),
//       u8 flags (bit 1: described, what follows holds; bit 0: the floor
//       repeats within the matcher's search; no other bit set), 48 bytes
//       of the index's descriptor (map/floor_index.h, signed, within
//       +-kDescriptorMax; all zero and bit 0 clear when not described)
//   u32 CRC-32 (zlib) of everything before it
// Versions 1 (cells * cells grey bytes a keyframe, no lo/hi) and 2 (no
// flags, no descriptor) are still read: version 1's keyframes packed as
// the map would have kept them, and the flags and descriptors of both
// worked out when the map takes the keyframes in (SavedKeyframe::described
// false); saved, they become version 3, still not described.
// Start-up and shut-down only (it allocates and does file I/O).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "base/se2.h"
#include "map/floor_image.h"
#include "map/floor_index.h"
#include "map/packed_floor.h"

namespace suelo::map {

constexpr uint32_t kMapFileVersion = 3;
constexpr uint32_t kMapFileOldestVersion = 1;

struct SavedKeyframe {
    int64_t t_ns = 0;
    Se2 pose;
    PackedFloor image;
    // Version 3 on: what the map worked out when it made the keyframe.
    bool described = false;
    bool repetitive = false;
    FloorDescriptor descriptor{};
};

struct SavedMap {
    FloorGrid grid;
    std::vector<SavedKeyframe> keyframes;
};

// 0, or -1 with the reason in `error`.
int save_map(const std::string& path, const SavedMap& map, std::string& error);
// Whether save_map can create its file at `path` (its directory writable),
// to be asked before a long run rather than after it; 0, or -1 and why.
int check_map_writable(const std::string& path, std::string& error);
// load_map refuses a file that is not a regular one, or holds more than
// max_keyframes (read no further than such a map could be).
int load_map(const std::string& path, SavedMap& map, std::string& error,
             uint32_t max_keyframes = UINT32_MAX);
// The same grid (cells, resolution, centre) as the camera's: a map made with
// another camera geometry cannot be matched. Empty when it is, else why not.
std::string grid_mismatch(const FloorGrid& map, const FloorGrid& camera);

}  // namespace suelo::map
