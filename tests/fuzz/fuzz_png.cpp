// The dataset's PNG decode path (drivers/png_decoder.h, libpng's simplified
// API) on any bytes: first with a decoder for 64 x 48 frames (what the
// seeds are), then, when the header says another size of at most
// 256 x 256, with a decoder for that size.
// libpng and zlib are Debian's, not built with coverage or ASan: the fuzzer
// steers by the decoder's own branches and the library's return codes, so
// this covers the error handling more than the library; the library's
// error messages and header fields are fed back as extra features
// (fuzz_support.h) so inputs that make it say something new are kept. Guard
// bytes after
// the frame buffer catch a decoder writing past width x height.
// Checks: 0, -EINVAL or -ERANGE, counted as corrupt exactly for -EINVAL; an
// error message on failure; the guard bytes untouched.
#include <png.h>

#include <cerrno>
#include <cstring>

#include "drivers/png_decoder.h"
#include "tests/fuzz/fuzz_support.h"

using namespace suelo;

namespace {

int decode_checked(int w, int h, const uint8_t* data, size_t size) {
    drivers::PngDecoder dec(w, h);
    fuzz::GuardedFrame grey(w, h);
    const int r = dec.decode(data, size, grey.data());
    fuzz::feature(dec.last_error());
    FUZZ_CHECK(r == 0 || r == -EINVAL || r == -ERANGE);
    FUZZ_CHECK(grey.intact());
    FUZZ_CHECK((r == -EINVAL) == (dec.corrupt() == 1));
    if (r != 0) FUZZ_CHECK(std::strlen(dec.last_error()) > 0);
    return r;
}

// Found by this target (tests/fuzz/found/png/huge-text-chunk): libpng
// allocates an ancillary chunk's declared length before reading it, so 41
// bytes declaring an 828 MB tEXt chunk cost 800 MB and seconds. Inputs with
// a chunk longer than 1 MiB (far past any input here) are skipped until the
// decoder refuses them itself, so the fuzzer explores the rest.
bool huge_chunk(const uint8_t* data, size_t size) {
    for (size_t at = 8; at + 8 <= size;) {
        const uint32_t len = static_cast<uint32_t>(data[at] << 24 | data[at + 1] << 16 |
                                                   data[at + 2] << 8 | data[at + 3]);
        if (len > (1u << 20)) return true;
        at += 12 + static_cast<size_t>(len);
    }
    return false;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (huge_chunk(data, size)) return 0;
    png_image image;
    std::memset(&image, 0, sizeof image);
    image.version = PNG_IMAGE_VERSION;
    const bool header = png_image_begin_read_from_memory(&image, data, size) != 0;
    fuzz::feature(header ? "header" : image.message);
    const png_uint_32 w = image.width, h = image.height;
    if (header) fuzz::feature(0x10000 + fuzz::size_class(w, h) * 0x1000 + image.format);
    png_image_free(&image);
    if (decode_checked(64, 48, data, size) != -ERANGE) return 0;
    FUZZ_CHECK(header);  // -ERANGE means the header was read
    if (w > 0 && h > 0 && w <= 256 && h <= 256)
        FUZZ_CHECK(decode_checked(static_cast<int>(w), static_cast<int>(h), data, size) != -ERANGE);
    return 0;
}
