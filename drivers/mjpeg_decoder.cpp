#include "drivers/mjpeg_decoder.h"

#include <turbojpeg.h>

#include <cerrno>
#include <cstdio>

namespace suelo::drivers {

MjpegDecoder::MjpegDecoder(int width, int height, bool fast_idct)
    : handle_(tjInitDecompress()),
      width_(width),
      height_(height),
      flags_(TJFLAG_STOPONWARNING | TJFLAG_NOREALLOC | (fast_idct ? TJFLAG_FASTDCT : 0)) {}

MjpegDecoder::~MjpegDecoder() {
    if (handle_) tjDestroy(static_cast<tjhandle>(handle_));
}

int MjpegDecoder::decode(const uint8_t* jpeg, size_t len, uint8_t* grey) {
    tjhandle h = static_cast<tjhandle>(handle_);
    if (!h || !jpeg || len < 4) {
        ++stats_.corrupt;
        std::snprintf(error_, sizeof error_, "empty or too short (%zu bytes)", len);
        return -EINVAL;
    }
    int w = 0, ht = 0, subsamp = 0, colorspace = 0;
    if (tjDecompressHeader3(h, jpeg, static_cast<unsigned long>(len), &w, &ht, &subsamp,
                            &colorspace) != 0) {
        ++stats_.corrupt;
        std::snprintf(error_, sizeof error_, "bad header: %s", tjGetErrorStr2(h));
        return -EINVAL;
    }
    if (w != width_ || ht != height_) {
        ++stats_.wrong_size;
        std::snprintf(error_, sizeof error_, "frame is %dx%d, expected %dx%d", w, ht, width_,
                      height_);
        return -ERANGE;
    }
    if (tjDecompress2(h, jpeg, static_cast<unsigned long>(len), grey, width_, width_, height_,
                      TJPF_GRAY, flags_) != 0) {
        ++stats_.corrupt;
        std::snprintf(error_, sizeof error_, "%s", tjGetErrorStr2(h));
        return -EINVAL;
    }
    ++stats_.decoded;
    return 0;
}

}  // namespace suelo::drivers
