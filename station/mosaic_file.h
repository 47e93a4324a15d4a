// The floor mosaic the station's page draws under the live trajectory
// (`suelo station --mosaic floor.png`): a PNG written by `suelo mosaic`,
// served as it is, and where it lies on the floor, from its "suelo-mosaic"
// text chunk (JSON: top_x_m and left_y_m, the floor coordinates of its top
// and left edges; m_per_px; width and height in pixels; x up, y left).
// The file comes from outside, so all of it is checked once at start: the
// PNG decoded whole by libpng (every CRC, the image data there and
// complete), its size and scale within what a floor mosaic can be.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace suelo::station {

struct MosaicPlacement {
    double top_x_m = 0, left_y_m = 0, m_per_px = 0;
    uint32_t width = 0, height = 0;
};

struct MosaicFile {
    std::string png;        // the file's bytes
    std::string placement;  // the five numbers, as JSON, for /mosaic.json
};

// The largest mosaic file served: base/input_file.h's InputKind::kMosaic.
// The largest side (suelo mosaic writes at most 8000 px), and the scale:
// 1 um to 1 m per pixel (the camera sees 0.13 mm per pixel).
constexpr uint32_t kMaxMosaicSide = 16384;
constexpr double kMinMPerPx = 1e-6, kMaxMPerPx = 1;
// The floor coordinates of its corner, in metres: a room, not a planet.
constexpr double kMaxMosaicOffsetM = 1e4;
// The placement chunk (suelo mosaic writes ~200 bytes).
constexpr size_t kMaxPlacementBytes = 4096;

// False with the reason in `error`, which names `path`: the file is not a
// regular file, is too large, is not a whole and valid PNG of a size in
// 1..kMaxMosaicSide a side, has no suelo-mosaic chunk (or two), or one
// without a usable placement.
bool load_mosaic_file(const std::string& path, MosaicFile& out, std::string& error);

// The PNG in memory, decoded whole by libpng: its size and the text of its
// suelo-mosaic chunk. False with the reason.
bool read_mosaic_png(const std::string& png, uint32_t& width, uint32_t& height, std::string& chunk,
                     std::string& error);

// The chunk's JSON (depth-bounded, type-checked) for an image of width x
// height: an object with the five numbers in range, width and height those
// of the image; other keys are ignored. False with the reason.
bool parse_mosaic_placement(const std::string& text, uint32_t width, uint32_t height,
                            MosaicPlacement& out, std::string& error);

// The placement as /mosaic.json serves it.
std::string placement_json(const MosaicPlacement& p);

}  // namespace suelo::station
