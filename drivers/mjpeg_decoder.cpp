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
    // A grey JPEG's only plane is the picture: decoded as a plane (raw data
    // out), the inverse DCT writes straight into `grey`, without the colour
    // stage's upsampling pass and row copy (0.15 M ARM instructions a
    // 640x480 frame). Colour JPEGs (a UVC camera's YCbCr) go through the
    // grey conversion, which skips the chroma's inverse DCT.
    int r = 0;
    if (subsamp == TJSAMP_GRAY) {
        unsigned char* planes[1] = {grey};
        int strides[1] = {width_};
        r = tjDecompressToYUVPlanes(h, jpeg, static_cast<unsigned long>(len), planes, width_,
                                    strides, height_, flags_);
    } else {
        r = tjDecompress2(h, jpeg, static_cast<unsigned long>(len), grey, width_, width_, height_,
                          TJPF_GRAY, flags_);
    }
    if (r != 0) {
        ++stats_.corrupt;
        std::snprintf(error_, sizeof error_, "%s", tjGetErrorStr2(h));
        return -EINVAL;
    }
    ++stats_.decoded;
    return 0;
}

}  // namespace suelo::drivers
