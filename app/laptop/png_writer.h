// 8-bit RGB PNG files (libpng), with text chunks: the floor mosaic carries
// where it lies on the floor in one, so the file alone is enough to place it.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

namespace suelo {

using PngText = std::vector<std::pair<std::string, std::string>>;  // keyword, text

// Writes width x height RGB pixels (rows top to bottom) to `f`, which stays
// open. False with the reason in `error`.
bool write_rgb_png(FILE* f, int width, int height, const uint8_t* rgb, const PngText& text,
                   std::string& error);

}  // namespace suelo
