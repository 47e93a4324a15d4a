// PNG frames (datasets may store frames losslessly) to 8-bit grey with
// libpng's simplified API, into a caller-owned width x height buffer.
#pragma once

#include <cstddef>
#include <cstdint>

namespace suelo::drivers {

class PngDecoder {
  public:
    PngDecoder(int width, int height) : width_(width), height_(height) {}
    // 0, -EINVAL for a corrupt file, -ERANGE for another size.
    int decode(const uint8_t* png, size_t len, uint8_t* grey);
    const char* last_error() const { return error_; }
    uint64_t corrupt() const { return corrupt_; }

  private:
    int width_, height_;
    uint64_t corrupt_ = 0;
    char error_[200] = "";
};

}  // namespace suelo::drivers
