// The encodings a frame stored as a whole image file comes in (a
// recording's mav0/cam0/data/*.jpg|png, handed out by the replay camera as
// hal::PixelFormat::kImageFile), told apart by the file's own signature.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace suelo::drivers {

enum class ImageFileKind : uint8_t { kJpeg, kPng };

// PNG when the bytes start with its signature; anything else is taken for
// JPEG (MJPEG as the camera sent it), whose decoder reports what it is not.
inline ImageFileKind image_file_kind(const uint8_t* data, size_t len) {
    static const uint8_t kPngSignature[4] = {0x89, 'P', 'N', 'G'};
    return len >= 4 && std::memcmp(data, kPngSignature, 4) == 0 ? ImageFileKind::kPng
                                                                : ImageFileKind::kJpeg;
}

}  // namespace suelo::drivers
