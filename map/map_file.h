// The floor map on disk (`suelo map --out`, `suelo run --map-out`, loaded
// by `--map`): the keyframes at their optimized poses, versioned and
// checksummed so that a truncated, corrupt or foreign file is refused with
// the reason, never half-loaded; written to a new temporary (never through
// a symlink), flushed, and renamed over the old. Little-endian, in order:
//   "SUELOMAP"  magic, 8 bytes
//   u32 version (2), u32 cells, f64 resolution_m, f64 centre_x, f64 centre_y
//   u32 keyframes, then per keyframe: i64 t_ns, f64 x, f64 y, f64 yaw,
//       u8 lo, u8 hi (lo < hi), (cells * cells + 1) / 2 bytes of 4-bit
//       codes (map/floor_image.h PackedFloor: the floor as the map keeps it)
//   u32 CRC-32 (zlib) of everything before it
// Version 1 (cells * cells grey bytes a keyframe, no lo/hi) is still read,
// its keyframes packed as the map would have kept them; saved, it becomes
// version 2.
// Start-up and shut-down only (it allocates and does file I/O).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "base/se2.h"
#include "map/floor_image.h"
#include "map/packed_floor.h"

namespace suelo::map {

constexpr uint32_t kMapFileVersion = 2;
constexpr uint32_t kMapFileOldestVersion = 1;

struct SavedKeyframe {
    int64_t t_ns = 0;
    Se2 pose;
    PackedFloor image;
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
