// The floor mosaic the station's page draws under the live trajectory
// (`suelo station --mosaic floor.png`): a PNG written by `suelo mosaic`,
// served as it is, and where it lies on the floor, from its "suelo-mosaic"
// text chunk (JSON: top_x_m and left_y_m, the floor coordinates of its top
// and left edges; m_per_px; width and height in pixels; x up, y left).
#pragma once

#include <string>

namespace suelo::station {

struct MosaicFile {
    std::string png;        // the file's bytes
    std::string placement;  // the chunk's JSON, checked
};

// The largest mosaic file served.
constexpr size_t kMaxMosaicBytes = 256u << 20;

// False with the reason in `error`: the file cannot be read, is too large,
// is not a PNG, has no suelo-mosaic chunk, or one without a usable placement.
bool load_mosaic_file(const std::string& path, MosaicFile& out, std::string& error);

// The text of the PNG's first tEXt chunk with this keyword. False when
// there is none, or the bytes are not a PNG (`error` says which).
bool png_text_chunk(const std::string& png, const std::string& keyword, std::string& text,
                    std::string& error);

}  // namespace suelo::station
