// Grey images: a non-owning view and an owning buffer allocated once.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace suelo::vo {

struct ImageView {
    const uint8_t* data = nullptr;
    int width = 0;
    int height = 0;
    int stride = 0;  // bytes per row
    const uint8_t* row(int y) const { return data + static_cast<long>(y) * stride; }
    uint8_t at(int x, int y) const { return row(y)[x]; }
};

class Image {
  public:
    Image() = default;
    Image(int width, int height) { resize(width, height); }
    // Start-up only: allocates.
    void resize(int width, int height) {
        width_ = width;
        height_ = height;
        pixels_.assign(static_cast<size_t>(width) * height, 0);
    }
    uint8_t* data() { return pixels_.data(); }
    uint8_t* row(int y) { return pixels_.data() + static_cast<long>(y) * width_; }
    int width() const { return width_; }
    int height() const { return height_; }
    ImageView view() const { return ImageView{pixels_.data(), width_, height_, width_}; }

  private:
    int width_ = 0;
    int height_ = 0;
    std::vector<uint8_t> pixels_;
};

}  // namespace suelo::vo
