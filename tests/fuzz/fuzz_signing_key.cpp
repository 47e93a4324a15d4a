// The MAVLink signing key file (firmware/signing_key.h): 64 hex digits and
// an optional line end, read by load_signing_key() from a file the target
// writes with mode 0600 (the loader refuses any other).
// Checks: a key loads exactly when the file is 64 hex digits, not all zero, plus line end
// characters (80 bytes at most), and then holds those
// digits; a refused one says why.
#include <cctype>
#include <cstdio>
#include <string>

#include "protocol/signing_key.h"
#include "tests/fuzz/fuzz_support.h"

using namespace suelo;

namespace {

bool well_formed(const uint8_t* d, size_t n) {
    while (n > 0 && (d[n - 1] == '\n' || d[n - 1] == '\r'))
        --n;
    if (n != 64) return false;
    bool all_zero = true;
    for (size_t i = 0; i < n; ++i) {
        if (!std::isxdigit(d[i])) return false;
        all_zero = all_zero && d[i] == '0';
    }
    return !all_zero;  // an all-zero key is refused (it is no secret)
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string& path = fuzz::scratch_file("key");  // mode 0600
    fuzz::write_file(path, data, size);
    mavlink::SigningKey key{};
    std::string error;
    const int r = load_signing_key(path, key, error);
    // Found by this target (tests/fuzz/found/signing_key/junk-after-80-bytes):
    // the loader read 80 bytes and never looked further; a file over 80
    // bytes is refused now.
    const bool expect = size <= 80 && well_formed(data, size);
    FUZZ_CHECK((r == 0) == expect);
    if (r != 0) {
        FUZZ_CHECK(r < 0 && !error.empty());
        return 0;
    }
    for (int i = 0; i < 32; ++i) {
        char hex[3];
        std::snprintf(hex, sizeof hex, "%02x", key.secret[i]);
        FUZZ_CHECK(std::tolower(data[2 * i]) == hex[0] && std::tolower(data[2 * i + 1]) == hex[1]);
    }
    return 0;
}
