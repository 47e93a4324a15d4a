#include "app/laptop/png_writer.h"

#include <png.h>

#include <csetjmp>

namespace suelo {
namespace {

void on_png_error(png_structp png, png_const_charp message) {
    *static_cast<std::string*>(png_get_error_ptr(png)) = message;
    png_longjmp(png, 1);
}

void on_png_warning(png_structp, png_const_charp) {}

// The writing proper; libpng reports errors by longjmp back here, so this
// function keeps no state of its own that the jump could leave stale.
bool write_rows(png_structp png, png_infop info, FILE* f, int width, int height, const uint8_t* rgb,
                const std::vector<png_text>& text) {
    if (setjmp(png_jmpbuf(png))) return false;
    png_init_io(png, f);
    png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 8,
                 PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
                 PNG_FILTER_TYPE_DEFAULT);
    png_set_text(png, info, text.data(), static_cast<int>(text.size()));
    png_write_info(png, info);
    for (int y = 0; y < height; ++y)
        png_write_row(png, rgb + static_cast<size_t>(y) * width * 3);
    png_write_end(png, info);
    return true;
}

}  // namespace

bool write_rgb_png(FILE* f, int width, int height, const uint8_t* rgb, const PngText& text,
                   std::string& error) {
    png_structp png =
        png_create_write_struct(PNG_LIBPNG_VER_STRING, &error, on_png_error, on_png_warning);
    png_infop info = png ? png_create_info_struct(png) : nullptr;
    if (!info) {
        png_destroy_write_struct(&png, nullptr);
        error = "libpng: out of memory";
        return false;
    }
    std::vector<png_text> chunks(text.size());
    for (size_t i = 0; i < text.size(); ++i) {
        chunks[i] = png_text{};
        chunks[i].compression = PNG_TEXT_COMPRESSION_NONE;
        chunks[i].key = const_cast<char*>(text[i].first.c_str());
        chunks[i].text = const_cast<char*>(text[i].second.c_str());
        chunks[i].text_length = text[i].second.size();
    }
    const bool ok = write_rows(png, info, f, width, height, rgb, chunks);
    png_destroy_write_struct(&png, &info);
    if (ok && (std::fflush(f) != 0 || std::ferror(f))) {
        error = "write failed";
        return false;
    }
    return ok;
}

}  // namespace suelo
