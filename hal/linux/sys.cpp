#include "hal/linux/sys.h"

#include <fcntl.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace suelo::hal {
namespace {

template <typename R>
R neg_errno(R r) {
    return r < 0 ? static_cast<R>(-errno) : r;
}

class LinuxSys final : public Sys {
  public:
    int open(const char* path, int flags) override {
        return neg_errno(::open(path, flags | O_CLOEXEC));
    }
    int close(int fd) override { return neg_errno(::close(fd)); }
    int ioctl(int fd, unsigned long request, void* arg) override {
        int r;
        do {
            r = ::ioctl(fd, request, arg);
        } while (r < 0 && errno == EINTR);
        return neg_errno(r);
    }
    ssize_t read(int fd, void* buf, size_t len) override { return neg_errno(::read(fd, buf, len)); }
    ssize_t write(int fd, const void* buf, size_t len) override {
        return neg_errno(::write(fd, buf, len));
    }
    int poll(struct pollfd* fds, nfds_t n, int timeout_ms) override {
        return neg_errno(::poll(fds, n, timeout_ms));
    }
    void* mmap(size_t len, int prot, int flags, int fd, off_t offset) override {
        return ::mmap(nullptr, len, prot, flags, fd, offset);
    }
    int munmap(void* addr, size_t len) override { return neg_errno(::munmap(addr, len)); }
    int tcgetattr(int fd, struct termios* t) override { return neg_errno(::tcgetattr(fd, t)); }
    int tcsetattr(int fd, int actions, const struct termios* t) override {
        return neg_errno(::tcsetattr(fd, actions, t));
    }
    int socket(int domain, int type, int protocol) override {
        return neg_errno(::socket(domain, type | SOCK_CLOEXEC, protocol));
    }
    int bind(int fd, const struct sockaddr* addr, socklen_t len) override {
        return neg_errno(::bind(fd, addr, len));
    }
    int getsockname(int fd, struct sockaddr* addr, socklen_t* len) override {
        return neg_errno(::getsockname(fd, addr, len));
    }
    ssize_t sendto(int fd, const void* buf, size_t len, int flags, const struct sockaddr* to,
                   socklen_t to_len) override {
        return neg_errno(::sendto(fd, buf, len, flags, to, to_len));
    }
    ssize_t recvfrom(int fd, void* buf, size_t len, int flags, struct sockaddr* from,
                     socklen_t* from_len) override {
        return neg_errno(::recvfrom(fd, buf, len, flags, from, from_len));
    }
    int setsockopt(int fd, int level, int name, const void* value, socklen_t len) override {
        return neg_errno(::setsockopt(fd, level, name, value, len));
    }
    int getsockopt(int fd, int level, int name, void* value, socklen_t* len) override {
        return neg_errno(::getsockopt(fd, level, name, value, len));
    }
};

}  // namespace

Sys& linux_sys() {
    static LinuxSys sys;
    return sys;
}

int sys_write_file(Sys& sys, const char* path, const char* text) {
    const int fd = sys.open(path, O_WRONLY);
    if (fd < 0) return fd;
    const size_t len = std::strlen(text);
    const ssize_t n = sys.write(fd, text, len);
    sys.close(fd);
    if (n < 0) return static_cast<int>(n);
    return static_cast<size_t>(n) == len ? 0 : -EIO;
}

}  // namespace suelo::hal
