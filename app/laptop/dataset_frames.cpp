#include "app/laptop/dataset_frames.h"

#include "base/input_file.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

namespace suelo {

bool load_dataset_frame(const hal::EurocDataset& ds, size_t k, drivers::MjpegDecoder& dec,
                        const vo::FlatField& flat, vo::Image& img, const char* tool) {
    const std::string& path = ds.frames[k].path;
    std::string bytes, error;
    if (!read_input_file(path, InputKind::kFrame, bytes, error)) {
        std::fprintf(stderr, "suelo %s: %s\n", tool, error.c_str());
        return false;
    }
    if (dec.decode(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), img.data()) != 0) {
        std::fprintf(stderr, "suelo %s: %s: %s\n", tool, path.c_str(), dec.last_error());
        return false;
    }
    flat.apply(img.data());
    return true;
}

}  // namespace suelo
