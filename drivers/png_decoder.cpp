#include "drivers/png_decoder.h"

#include <png.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace suelo::drivers {

int PngDecoder::decode(const uint8_t* data, size_t len, uint8_t* grey) {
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
