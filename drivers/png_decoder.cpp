#include "drivers/png_decoder.h"

#include <png.h>

#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>

namespace suelo::drivers {
namespace {

// libpng allocates what a chunk declares before it reads it: a 41-byte file
// declaring an 828 MB text chunk cost 813 MB and 3.7 s
// (tests/fuzz/found/png/huge-text-chunk). Every chunk must fit in the
// bytes actually there; this walks the chunk framing only (length, type,
// data, CRC) and leaves the decoding to libpng.
bool chunks_fit(const uint8_t* d, size_t len, char* why, size_t why_len) {
    size_t at = 8;  // the signature (libpng checks it)
    while (at + 8 <= len) {
        const uint32_t n =
            static_cast<uint32_t>(d[at]) << 24 | d[at + 1] << 16 | d[at + 2] << 8 | d[at + 3];
        if (n > len - at - 8) {
            char type[5];
            for (int i = 0; i < 4; ++i)
                type[i] = std::isalpha(d[at + 4 + i]) ? static_cast<char>(d[at + 4 + i]) : '?';
            type[4] = 0;
            std::snprintf(why, why_len,
                          "truncated or corrupt: chunk %s declares %u bytes, %zu follow", type, n,
                          len - at - 8);
            return false;
        }
        if (std::memcmp(d + at + 4, "IEND", 4) == 0) return true;
        at += 12 + n;
    }
    return true;  // a truncated tail: libpng says what is missing
}

}  // namespace

int PngDecoder::decode(const uint8_t* data, size_t len, uint8_t* grey) {
    char why[96];
    if (len >= 8 && !chunks_fit(data, len, why, sizeof why)) {
        ++corrupt_;
        std::snprintf(error_, sizeof error_, "bad PNG: %s", why);
        return -EINVAL;
    }
    png_image image;
    std::memset(&image, 0, sizeof image);
    image.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_memory(&image, data, len)) {
        ++corrupt_;
        std::snprintf(error_, sizeof error_, "bad PNG: %s", image.message);
        return -EINVAL;
    }
    if (static_cast<int>(image.width) != width_ || static_cast<int>(image.height) != height_) {
        std::snprintf(error_, sizeof error_, "frame is %ux%u, expected %dx%d", image.width,
                      image.height, width_, height_);
        png_image_free(&image);
        return -ERANGE;
    }
    image.format = PNG_FORMAT_GRAY;
    if (!png_image_finish_read(&image, nullptr, grey, width_, nullptr)) {
        ++corrupt_;
        std::snprintf(error_, sizeof error_, "bad PNG: %s", image.message);
        png_image_free(&image);
        return -EINVAL;
    }
    return 0;
}

}  // namespace suelo::drivers
