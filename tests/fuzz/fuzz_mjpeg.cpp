// The camera's MJPEG decode path (drivers/mjpeg_decoder.h, libjpeg-turbo)
// on any bytes: first with a decoder for 64 x 48 frames (what the seeds
// are), then, when the header says another size of at most 256 x 256, with a
// decoder for that size, as a camera configured for it would.
// libjpeg-turbo is Debian's, not built with coverage or ASan: the fuzzer
// steers by the decoder's own branches and the library's return codes, so
// this covers the error handling more than the library; the library's
// error messages and header fields are fed back as extra features
// (fuzz_support.h) so inputs that make it say something new are kept. Guard
// bytes after
// the frame buffer catch a decoder writing past width x height.
// Checks: 0, -EINVAL or -ERANGE, counted; an error message on failure; the
// guard bytes untouched.
#include <turbojpeg.h>

#include <cerrno>
#include <cstring>

#include "drivers/mjpeg_decoder.h"
#include "tests/fuzz/fuzz_support.h"

using namespace suelo;

namespace {

int decode_checked(int w, int h, const uint8_t* data, size_t size) {
    drivers::MjpegDecoder dec(w, h);
    FUZZ_CHECK(dec.ok());
    fuzz::GuardedFrame grey(w, h);
    const int r = dec.decode(data, size, grey.data());
    fuzz::feature(dec.last_error());
    FUZZ_CHECK(r == 0 || r == -EINVAL || r == -ERANGE);
    FUZZ_CHECK(grey.intact());
    const drivers::DecoderStats& s = dec.stats();
    FUZZ_CHECK(s.decoded + s.corrupt + s.wrong_size == 1);
    FUZZ_CHECK((r == 0) == (s.decoded == 1));
    FUZZ_CHECK((r == -ERANGE) == (s.wrong_size == 1));
    if (r != 0) FUZZ_CHECK(std::strlen(dec.last_error()) > 0);
    return r;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    tjhandle h = tjInitDecompress();
    int w = 0, ht = 0, sub = 0, cs = 0;
    const bool header =
        tjDecompressHeader3(h, data, static_cast<unsigned long>(size), &w, &ht, &sub, &cs) == 0;
    fuzz::feature(header ? "header" : tjGetErrorStr2(h));
    tjDestroy(h);
    if (header) fuzz::feature(0x1000 + fuzz::size_class(w, ht) * 0x100 + sub * 0x10 + cs);
    if (decode_checked(64, 48, data, size) != -ERANGE) return 0;
    FUZZ_CHECK(header);  // -ERANGE means the header was read
    if (w > 0 && ht > 0 && w <= 256 && ht <= 256)
        FUZZ_CHECK(decode_checked(w, ht, data, size) != -ERANGE);
    return 0;
}
