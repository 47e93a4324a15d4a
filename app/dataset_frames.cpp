#include "app/dataset_frames.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

namespace suelo {

bool load_dataset_frame(const hal::EurocDataset& ds, size_t k, drivers::MjpegDecoder& dec,
                        const vo::FlatField& flat, vo::Image& img, const char* tool) {
    const std::string& path = ds.frames[k].path;
    FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) {
        std::fprintf(stderr, "suelo %s: %s: %s\n", tool, path.c_str(), std::strerror(errno));
        return false;
    }
    std::vector<uint8_t> bytes;
    uint8_t buf[65536];
    size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, f)) > 0)
        bytes.insert(bytes.end(), buf, buf + n);
    std::fclose(f);
    if (dec.decode(bytes.data(), bytes.size(), img.data()) != 0) {
        std::fprintf(stderr, "suelo %s: %s: %s\n", tool, path.c_str(), dec.last_error());
        return false;
    }
    flat.apply(img.data());
    return true;
}

}  // namespace suelo
