#include "base/input_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace suelo {
namespace {

constexpr size_t kChunk = 64 * 1024;

}  // namespace

const char* file_type_name(unsigned mode) {
    if (S_ISREG(mode)) return "a regular file";
    if (S_ISDIR(mode)) return "a directory";
    if (S_ISFIFO(mode)) return "a FIFO";
    if (S_ISSOCK(mode)) return "a socket";
    if (S_ISCHR(mode)) return "a character device";
    if (S_ISBLK(mode)) return "a block device";
    return "not a regular file";
}

InputFile::~InputFile() {
    if (fd_ >= 0) ::close(fd_);
}

bool InputFile::refuse(Refusal why, const std::string& text) {
    refusal_ = why;
    error_ = path_ + ": " + text;
    return false;
}

bool InputFile::missing() const {
    return refusal_ == Refusal::kCannotOpen && errno_ == ENOENT;
}

InputOpen open_input(const char* path, InputKind kind, uint64_t max_bytes) {
    const uint64_t bound = input_limits(kind).max_bytes;
    InputOpen r;
    // O_NONBLOCK: opening a FIFO for reading would wait for a writer, for
    // ever; the fstat of the descriptor (not of the name: no race) then
    // refuses anything but a regular file. O_NOCTTY: a terminal given as a
    // file never becomes ours.
    const int fd = ::open(path, O_RDONLY | O_CLOEXEC | O_NONBLOCK | O_NOCTTY);
    struct stat st {};
    if (fd < 0 || ::fstat(fd, &st) != 0) {
        r.sys_errno = errno;
        r.refusal = InputRefusal::kCannotOpen;
        if (fd >= 0) ::close(fd);
        return r;
    }
    r.mode = st.st_mode;
    r.size = static_cast<uint64_t>(st.st_size);
    if (!S_ISREG(st.st_mode))
        r.refusal = InputRefusal::kNotRegular;
    else if (r.size > (max_bytes > 0 && max_bytes < bound ? max_bytes : bound))
        r.refusal = InputRefusal::kTooLarge;
    if (r.refusal == InputRefusal::kNone) {
        r.fd = fd;
        return r;
    }
    ::close(fd);
    return r;
}

bool InputFile::open(const std::string& path, InputKind kind, uint64_t max_bytes) {
    path_ = path;
    limits_ = input_limits(kind);
    max_bytes_ = max_bytes > 0 && max_bytes < limits_.max_bytes ? max_bytes : limits_.max_bytes;
    const InputOpen r = open_input(path.c_str(), kind, max_bytes);
    fd_ = r.fd;
    errno_ = r.sys_errno;
    size_ = r.size;
    switch (r.refusal) {
        case Refusal::kNone:
            return true;
        case Refusal::kCannotOpen:
            return refuse(r.refusal, std::string("cannot open: ") + std::strerror(errno_));
        case Refusal::kNotRegular:
            return refuse(r.refusal,
                          std::string("not a regular file (") + file_type_name(r.mode) + ")");
        default:
            return refuse(r.refusal, std::string("too large for ") + limits_.what + " (" +
                                         std::to_string(size_) + " bytes, the limit " +
                                         std::to_string(max_bytes_) + ")");
    }
}

ptrdiff_t InputFile::read(void* buf, size_t n) {
    if (fd_ < 0 || refusal_ != Refusal::kNone) return -1;
    for (;;) {
        const ssize_t r = ::read(fd_, buf, n);
        if (r < 0 && errno == EINTR) continue;
        if (r < 0) {
            errno_ = errno;
            refuse(Refusal::kReadError, std::string("read: ") + std::strerror(errno_));
            return -1;
        }
        read_ += static_cast<uint64_t>(r);
        // A file that grows while it is read (a recording still running, an
        // attacker appending) is held to the same bound as at open.
        if (read_ > max_bytes_) {
            refuse(Refusal::kReadError, std::string("grew past the limit for ") + limits_.what +
                                            " (" + std::to_string(max_bytes_) +
                                            " bytes) while read");
            return -1;
        }
        return r;
    }
}

// More bytes into buf_ (what was consumed dropped first); false at the end
// or on a refusal.
bool InputFile::fill() {
    if (eof_) return false;
    buf_.erase(0, pos_);
    pos_ = 0;
    const size_t had = buf_.size();
    buf_.resize(had + kChunk);
    const ptrdiff_t r = read(&buf_[had], kChunk);
    buf_.resize(had + (r > 0 ? static_cast<size_t>(r) : 0));
    if (r <= 0) eof_ = true;
    return r > 0;
}

bool InputFile::next_line(std::string& line) {
    if (fd_ < 0 || refusal_ != Refusal::kNone) return false;
    const size_t limit = limits_.max_line;
    size_t from = pos_;  // where the search for '\n' goes on
    for (;;) {
        const size_t nl = buf_.find('\n', from);
        const size_t end = nl == std::string::npos ? buf_.size() : nl;
        if (limit > 0 && end - pos_ > limit) {
            refuse(Refusal::kLineTooLong, "");
            error_ = path_ + ":" + std::to_string(line_ + 1) + ": a line over " +
                     std::to_string(limit) + " bytes (the limit for " + limits_.what + ")";
            return false;
        }
        if (nl == std::string::npos) {
            const size_t unread = buf_.size() - pos_;
            if (fill()) {
                from = unread;  // fill() moved the unread part to the front
                continue;
            }
            if (refusal_ != Refusal::kNone || pos_ == buf_.size()) return false;  // the end
        }
        const size_t stop = nl == std::string::npos ? buf_.size() : nl;
        line.assign(buf_, pos_, stop - pos_);
        ended_line_ = nl != std::string::npos;
        pos_ = ended_line_ ? nl + 1 : buf_.size();
        ++line_;
        return true;
    }
}

bool InputFile::read_all(std::string& out) {
    out.clear();
    if (fd_ < 0 || refusal_ != Refusal::kNone) return false;
    std::string line;
    if (limits_.max_line > 0) {
        while (next_line(line)) {
            out += line;
            if (ended_line_) out += '\n';
        }
        return refusal_ == Refusal::kNone;
    }
    out.reserve(static_cast<size_t>(size_));
    char chunk[kChunk];
    ptrdiff_t r;
    while ((r = read(chunk, sizeof chunk)) > 0)
        out.append(chunk, static_cast<size_t>(r));
    return r == 0;
}

bool read_input_file(const std::string& path, InputKind kind, std::string& out,
                     std::string& error) {
    InputFile f;
    if (!f.open(path, kind) || !f.read_all(out)) return error = f.error(), false;
    return true;
}

}  // namespace suelo
