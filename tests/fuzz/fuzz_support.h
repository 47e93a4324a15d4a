// Helpers shared by the fuzz targets: a check that aborts with a message
// (libFuzzer saves the input that reached it), the fixed signing key, and
// the "make it valid" pass that lets the fuzzer get past a CRC and a
// signature it cannot guess.
#pragma once

#include <nettle/sha2.h>
#include <unistd.h>

#include <cctype>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "protocol/mavlink.h"

// A property the code under test promises; on failure the input is a crash.
#define FUZZ_CHECK(cond)                                                                       \
    do {                                                                                       \
        if (!(cond)) {                                                                         \
            std::fprintf(stderr, "%s:%d: FUZZ_CHECK(%s) failed\n", __FILE__, __LINE__, #cond); \
            std::abort();                                                                      \
        }                                                                                      \
    } while (0)

namespace suelo::fuzz {

// The key the corpora are signed with (tests/fuzz/make_seeds.cpp uses it too).
inline mavlink::SigningKey test_key() {
    mavlink::SigningKey k;
    for (int i = 0; i < 32; ++i)
        k.secret[i] = static_cast<uint8_t>(0x5a ^ (7 * i));
    return k;
}

// Walks `d` as MAVLink 2 frames: wherever a header with valid flags and a
// known message id has all its bytes, rewrites its CRC and, when it is
// signed and a key is given, its signature (SHA-256 over key, frame and
// the link id and timestamp bytes already there). The fuzzer then explores
// what comes after the checks: lengths, timestamps, targets, payloads.
inline void fix_frames(uint8_t* d, size_t n, const mavlink::SigningKey* key) {
    using namespace mavlink;
    size_t k = 0;
    while (k + kHeaderLen <= n) {
        uint8_t* f = d + k;
        const size_t len = f[1];
        const bool is_signed = (f[2] & kIncompatSigned) != 0;
        const size_t total = kHeaderLen + len + 2 + (is_signed ? kSignatureLen : 0);
        const uint32_t msgid = f[7] | (f[8] << 8) | (static_cast<uint32_t>(f[9]) << 16);
        const MessageInfo* info = find_message(msgid);
        if (f[0] != kStx || (f[2] & ~kIncompatSigned) || !info || k + total > n) {
            ++k;
            continue;
        }
        uint16_t crc = crc_x25(f + 1, kHeaderLen - 1 + len);
        crc = crc_accumulate(info->crc_extra, crc);
        f[kHeaderLen + len] = static_cast<uint8_t>(crc);
        f[kHeaderLen + len + 1] = static_cast<uint8_t>(crc >> 8);
        if (is_signed && key) {
            sha256_ctx ctx;
            sha256_init(&ctx);
            sha256_update(&ctx, sizeof key->secret, key->secret);
            sha256_update(&ctx, kHeaderLen + len + 2 + 7, f);
            uint8_t digest[SHA256_DIGEST_SIZE];
            sha256_digest(&ctx, sizeof digest, digest);
            std::memcpy(f + kHeaderLen + len + 2 + 7, digest, 6);
        }
        k += total;
    }
}

// Coverage for code that is not instrumented (Debian's libjpeg-turbo and
// libpng): libFuzzer also counts these counters, so an input that makes the
// library say something new (another error message, another kind of header)
// is kept even though no instrumented branch told it apart. Keep the values
// coarse: each distinct one is a feature, and a feature per image size or
// per byte count in a message would flood the corpus.
inline void feature(uint64_t v) {
    __attribute__((section("__libfuzzer_extra_counters"))) static uint8_t counters[4096];
    v ^= v >> 33;
    v *= 0xff51afd7ed558ccdull;
    v ^= v >> 33;
    uint8_t& c = counters[v % sizeof counters];
    if (c < 255) ++c;
}
// A message without what varies from input to input: what comes before its
// last ": " (libpng's chunk name, libjpeg's category), numbers and 0x...
// hex ("Not a JPEG file: starts with 0x12 0x34" = "starts with 0x 0x").
inline void feature(const char* text) {
    const char* p = text;
    for (const char* q = text; *q; ++q)
        if (q[0] == ':' && q[1] == ' ') p = q + 2;
    uint64_t h = 1469598103934665603ull;  // FNV-1a
    for (; *p; ++p) {
        if (p[0] == '0' && p[1] == 'x') {
            p += 2;
            while (std::isxdigit(static_cast<unsigned char>(*p)))
                ++p;
            if (!*p) break;
        }
        if (*p < '0' || *p > '9') h = (h ^ static_cast<uint8_t>(*p)) * 1099511628211ull;
    }
    feature(h);
}
// 0: the seeds' 64 x 48, 1: another size the target decodes, 2: too large.
inline int size_class(uint64_t w, uint64_t h) {
    return w == 64 && h == 48 ? 0 : w <= 256 && h <= 256 ? 1 : 2;
}

// For loaders that take a path: a file in /dev/shm (tmpfs, so no disk I/O
// per input), mode 0600, removed at exit. One per target, made on first use.
inline const std::string& scratch_file(const char* name) {
    static std::string path;
    if (path.empty()) {
        std::string tmpl = std::string("/dev/shm/suelo-fuzz-") + name + "-XXXXXX";
        const int fd = mkstemp(tmpl.data());
        FUZZ_CHECK(fd >= 0);
        ::close(fd);
        path = tmpl;
        std::atexit([] { ::unlink(path.c_str()); });
    }
    return path;
}

// Replaces a file's contents (its mode stays).
inline void write_file(const std::string& path, const uint8_t* data, size_t size) {
    FILE* f = std::fopen(path.c_str(), "wb");
    FUZZ_CHECK(f != nullptr);
    FUZZ_CHECK(std::fwrite(data, 1, size, f) == size);
    std::fclose(f);
}

// A width x height frame with guard bytes after it: Debian's decoders are
// not built with ASan, so a write past the frame is caught this way.
class GuardedFrame {
  public:
    GuardedFrame(int width, int height)
        : size_(static_cast<size_t>(width) * height), buf_(size_ + kGuard, kGuardByte) {}
    uint8_t* data() { return buf_.data(); }
    bool intact() const {
        for (size_t i = size_; i < buf_.size(); ++i)
            if (buf_[i] != kGuardByte) return false;
        return true;
    }

  private:
    static constexpr size_t kGuard = 64;
    static constexpr uint8_t kGuardByte = 0xa5;
    size_t size_;
    std::vector<uint8_t> buf_;
};

// Reads fuzz input front to back: fixed fields, then length-prefixed records.
class Input {
  public:
    Input(const uint8_t* data, size_t size) : p_(data), n_(size) {}
    bool empty() const { return n_ == 0; }
    size_t left() const { return n_; }
    uint8_t u8() {
        if (n_ == 0) return 0;
        --n_;
        return *p_++;
    }
    uint16_t u16() { return static_cast<uint16_t>(u8() | (u8() << 8)); }
    uint64_t u48() {
        uint64_t v = 0;
        for (int i = 0; i < 6; ++i)
            v |= static_cast<uint64_t>(u8()) << (8 * i);
        return v;
    }
    // The next `len` bytes (fewer at the end of the input).
    const uint8_t* bytes(size_t len, size_t& got) {
        got = len < n_ ? len : n_;
        const uint8_t* r = p_;
        p_ += got;
        n_ -= got;
        return r;
    }

  private:
    const uint8_t* p_;
    size_t n_;
};

}  // namespace suelo::fuzz
