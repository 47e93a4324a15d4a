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

int failed(std::string& error, const std::string& path, const std::string& why, int err) {
    error = path + ": " + why;
    return err;
}

}  // namespace

int load_signing_key(const std::string& path, mavlink::SigningKey& key, std::string& error) {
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
    char text[80];
    ssize_t n = -1;
    int err = 0;
    std::string why;
    if (!S_ISREG(st.st_mode)) {
        why = std::string("the signing key must be a regular file; this is ") +
              file_type_name(st.st_mode);
        err = -EINVAL;
    } else if (st.st_size > static_cast<off_t>(sizeof text)) {
        // Before the owner and mode: a file that cannot be a key (/etc/shadow
        // named as the key, as root) is refused as no key, never with a
        // chmod to run on it.
        // 64 digits and line ends fit in 80 bytes; more is not a key file
        // (tests/fuzz/found/signing_key/junk-after-80-bytes).
        why = "a signing key file is 64 hex digits and a line end; this one has " +
              std::to_string(static_cast<long long>(st.st_size)) + " bytes";
        err = -EINVAL;
    } else if (st.st_uid != geteuid()) {
        why = "the signing key belongs to uid " + std::to_string(st.st_uid) +
              ", not to this user (uid " + std::to_string(geteuid()) + ")";
        err = -EPERM;
    } else if (st.st_mode & 077) {
        char mode[8];
        std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
        why = std::string("the signing key is accessible to others (mode ") + mode +
              "); run: chmod 600 " + path;
        err = -EPERM;
    } else {
        n = ::read(fd, text, sizeof text);
        if (n < 0) {
            err = -errno;
            why = std::string("read: ") + std::strerror(errno);
        }
    }
    ::close(fd);
    if (err) return failed(error, path, why, err);
    size_t len = static_cast<size_t>(n);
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
