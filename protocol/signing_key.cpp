#include "protocol/signing_key.h"

#include <fcntl.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "base/input_file.h"

namespace suelo {
namespace {

int hex_value(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

// 64 digits and line ends fit; more is not a key file.
constexpr size_t kMaxKeyFileBytes = 80;

int failed(std::string& error, const std::string& path, const std::string& why, int err) {
    error = path + ": " + why;
    return err;
}

}  // namespace

namespace {

// Why a key file's metadata refuses it (and the negative errno), or 0.
int check_key_file(const struct stat& st, const std::string& path, std::string& why) {
    if (!S_ISREG(st.st_mode)) {
        why = std::string("the signing key must be a regular file; this is ") +
              file_type_name(st.st_mode);
        return -EINVAL;
    }
    if (st.st_size > static_cast<off_t>(kMaxKeyFileBytes)) {
        // Before the owner and mode: a file that cannot be a key (/etc/shadow
        // named as the key, as root) is refused as no key, never with a
        // chmod to run on it.
        // 64 digits and line ends fit in 80 bytes; more is not a key file
        // (tests/fuzz/found/signing_key/junk-after-80-bytes).
        why = "a signing key file is 64 hex digits and a line end; this one has " +
              std::to_string(static_cast<long long>(st.st_size)) + " bytes";
        return -EINVAL;
    }
    if (st.st_uid != geteuid()) {
        why = "the signing key belongs to uid " + std::to_string(st.st_uid) +
              ", not to this user (uid " + std::to_string(geteuid()) + ")";
        return -EPERM;
    }
    if (st.st_mode & 077) {
        char mode[8];
        std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
        why = std::string("the signing key is accessible to others (mode ") + mode +
              "); run: chmod 600 " + path;
        return -EPERM;
    }
    return 0;
}

// The key file's bytes into text (at most kMaxKeyFileBytes): their count, or
// a negative errno (error set).
ssize_t read_key_file(const std::string& path, char* text, std::string& error) {
    // O_NONBLOCK: opening a FIFO for reading would otherwise wait for a
    // writer, forever and with the stop signals blocked; the fstat below
    // refuses anything but a regular file (the one we opened: no race).
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK | O_NOCTTY);
    if (fd < 0) {
        const int e = errno;
        return failed(error, path,
                      e == ELOOP ? std::string("the signing key is a symbolic link; set "
                                               "telemetry.signing_key_file to the file itself")
                                 : std::string("cannot open the signing key: ") + std::strerror(e),
                      -e);
    }
    struct stat st {};
    if (fstat(fd, &st) != 0) {
        const int e = errno;
        ::close(fd);
        return failed(error, path, std::string("fstat: ") + std::strerror(e), -e);
    }
    std::string why;
    ssize_t n = check_key_file(st, path, why);
    if (n == 0) {
        n = ::read(fd, text, kMaxKeyFileBytes);
        if (n < 0) {
            n = -errno;
            why = std::string("read: ") + std::strerror(errno);
        }
    }
    ::close(fd);
    return n < 0 ? failed(error, path, why, static_cast<int>(n)) : n;
}

// 64 hex digits (line ends after them dropped) into the key's secret, which
// must not be all zeros. 0, or -EINVAL (error set).
int parse_key_text(const std::string& path, const char* text, size_t len, mavlink::SigningKey& key,
                   std::string& error) {
    while (len > 0 && (text[len - 1] == '\n' || text[len - 1] == '\r'))
        --len;
    if (len != 64)
        return failed(error, path,
                      "a signing key is 64 hex digits (32 bytes); this file has " +
                          std::to_string(len) + " characters",
                      -EINVAL);
    for (int i = 0; i < 32; ++i) {
        const int hi = hex_value(text[2 * i]), lo = hex_value(text[2 * i + 1]);
        if (hi < 0 || lo < 0)
            return failed(
                error, path,
                "not a hex digit at character " + std::to_string(2 * i + (hi < 0 ? 1 : 2)),
                -EINVAL);
        key.secret[i] = static_cast<uint8_t>(hi << 4 | lo);
    }
    uint8_t any = 0;
    for (uint8_t b : key.secret)
        any = static_cast<uint8_t>(any | b);
    if (any == 0)
        return failed(error, path,
                      "the signing key is all zeros, which anyone can guess; make one with "
                      "suelo keygen",
                      -EINVAL);
    return 0;
}

}  // namespace

int load_signing_key(const std::string& path, mavlink::SigningKey& key, std::string& error) {
    char text[kMaxKeyFileBytes];
    const ssize_t n = read_key_file(path, text, error);
    if (n < 0) return static_cast<int>(n);
    return parse_key_text(path, text, static_cast<size_t>(n), key, error);
}

int create_signing_key(const std::string& path, std::string& error) {
    uint8_t secret[32];
    size_t got = 0;
    while (got < sizeof secret) {
        const ssize_t r = getrandom(secret + got, sizeof secret - got, 0);
        if (r < 0) {
            if (errno == EINTR) continue;
            return failed(error, path, std::string("getrandom: ") + std::strerror(errno), -errno);
        }
        got += static_cast<size_t>(r);
    }
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
    if (fd < 0) {
        const int e = errno;
        return failed(error, path,
                      e == EEXIST ? std::string("exists already; not overwriting a key")
                                  : std::string("cannot create: ") + std::strerror(e),
                      -e);
    }
    char hex[66];
    for (int i = 0; i < 32; ++i)
        std::snprintf(hex + 2 * i, 3, "%02x", secret[i]);
    hex[64] = '\n';
    const ssize_t w = ::write(fd, hex, 65);
    const int e = w == 65 ? 0 : (w < 0 ? errno : EIO);
    if (::fsync(fd) != 0 && e == 0) {
        ::close(fd);
        return failed(error, path, std::string("fsync: ") + std::strerror(errno), -errno);
    }
    ::close(fd);
    if (e) {
        ::unlink(path.c_str());
        return failed(error, path, std::string("write: ") + std::strerror(e), -e);
    }
    return 0;
}

}  // namespace suelo
