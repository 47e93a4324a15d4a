#include "dataset/record_files.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace suelo {
namespace {

class LinuxFileWriter final : public FileWriter {
  public:
    int create(const char* path) override {
        const int fd = ::open(path, O_WRONLY | O_CREAT | O_TRUNC | O_APPEND | O_CLOEXEC, 0644);
        return fd < 0 ? -errno : fd;
    }
    ssize_t write(int fd, const void* buf, size_t len) override {
        const ssize_t n = ::write(fd, buf, len);
        return n < 0 ? -errno : n;
    }
    int truncate(int fd, off_t len) override { return ::ftruncate(fd, len) < 0 ? -errno : 0; }
    int sync(int fd) override { return ::fdatasync(fd) < 0 ? -errno : 0; }
    int close(int fd) override { return ::close(fd) < 0 ? -errno : 0; }
    int remove(const char* path) override { return ::unlink(path) < 0 ? -errno : 0; }
};

}  // namespace

FileWriter& linux_file_writer() {
    static LinuxFileWriter w;
    return w;
}

int write_all(FileWriter& fs, int fd, const void* buf, size_t len, size_t& written) {
    const auto* p = static_cast<const uint8_t*>(buf);
    written = 0;
    while (written < len) {
        const ssize_t n = fs.write(fd, p + written, len - written);
        if (n == -EINTR) continue;
        if (n < 0) return static_cast<int>(n);
        if (n == 0) return -ENOSPC;  // no progress: the device takes no more
        written += static_cast<size_t>(n);
    }
    return 0;
}

IndexFile::~IndexFile() {
    close();
}

int IndexFile::open(FileWriter& fs, const std::string& path) {
    fs_ = &fs;
    path_ = path;
    buf_.assign(kBufferBytes, '\0');
    len_ = 0;
    size_ = 0;
    fd_ = fs.create(path.c_str());
    return fd_ < 0 ? fd_ : 0;
}

int IndexFile::append(const char* row, size_t len) {
    if (fd_ < 0) return -EBADF;
    if (len_ + len > buf_.size()) {
        if (const int r = flush(); r < 0) return r;
        if (len > buf_.size()) return -EMSGSIZE;
    }
    std::memcpy(buf_.data() + len_, row, len);
    len_ += len;
    return 0;
}

int IndexFile::flush() {
    if (fd_ < 0) return -EBADF;
    size_t written = 0;
    const int r = write_all(*fs_, fd_, buf_.data(), len_, written);
    size_t whole = written;
    if (r < 0) {
        // Keep whole rows only: cut the file back to the last newline written.
        while (whole > 0 && buf_[whole - 1] != '\n')
            --whole;
        if (whole != written) fs_->truncate(fd_, size_ + static_cast<off_t>(whole));
    }
    size_ += static_cast<off_t>(whole);
    std::memmove(buf_.data(), buf_.data() + whole, len_ - whole);
    len_ -= whole;
    return r;
}

int IndexFile::sync() {
    const int r = flush();
    if (r < 0) return r;
    return fs_->sync(fd_);
}

int IndexFile::close() {
    if (fd_ < 0) return 0;
    int r = flush();
    const int c = fs_->close(fd_);
    fd_ = -1;
    return r < 0 ? r : c;
}

}  // namespace suelo
