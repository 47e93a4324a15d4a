// MJPEG (and plain JPEG) frames to 8-bit grey with libjpeg-turbo's TurboJPEG
// API, straight into a caller-owned buffer of the configured size. UVC
// cameras deliver corrupt and truncated frames now and then: any warning
// from the decoder (premature end of data, corrupt segment) makes the frame
// fail, so a damaged frame is skipped and counted, never used.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace suelo::drivers {

struct DecoderStats {
    uint64_t decoded = 0;
    uint64_t corrupt = 0;     // decoder errors and warnings
    uint64_t wrong_size = 0;  // valid JPEG of another resolution
};

class MjpegDecoder {
  public:
    // fast_idct: libjpeg-turbo's fast integer IDCT (TJFLAG_FASTDCT), a third
    // of the accurate one's cost on ARM NEON, within about one grey level.
    MjpegDecoder(int width, int height, bool fast_idct = false);
    ~MjpegDecoder();
    MjpegDecoder(const MjpegDecoder&) = delete;
    MjpegDecoder& operator=(const MjpegDecoder&) = delete;

    // Decodes `jpeg` into `grey` (width * height bytes, stride = width).
    // Returns 0, -EINVAL for a corrupt/truncated frame, -ERANGE for a frame
    // of another size. last_error() says what the decoder reported.
    int decode(const uint8_t* jpeg, size_t len, uint8_t* grey);
    const char* last_error() const { return error_; }
    const DecoderStats& stats() const { return stats_; }
    bool ok() const { return handle_ != nullptr; }

  private:
    void* handle_;
    int width_, height_;
    int flags_;
    DecoderStats stats_;
    char error_[200] = "";
};

}  // namespace suelo::drivers
