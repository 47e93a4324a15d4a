// The syscall boundary of the Linux backends. Every backend reaches the
// kernel through a Sys it was given, never directly, so tests can put an
// emulated device (hal/fake/fake_sys.h) where the kernel would be: these
// machines have no I2C, GPIO, PWM or camera devices and cannot load modules.
//
// Each call returns what the libc call returns, except that failures return
// -errno instead of -1 with errno set.
#pragma once

#include <poll.h>
#include <sys/socket.h>
#include <sys/types.h>
#include <termios.h>

#include <cerrno>
#include <cstddef>

namespace suelo::hal {

class Sys {
  public:
    virtual ~Sys() = default;
    virtual int open(const char* path, int flags) = 0;
    virtual int close(int fd) = 0;
    virtual int ioctl(int fd, unsigned long request, void* arg) = 0;
    virtual ssize_t read(int fd, void* buf, size_t len) = 0;
    virtual ssize_t write(int fd, const void* buf, size_t len) = 0;
    virtual int poll(struct pollfd* fds, nfds_t n, int timeout_ms) = 0;
    virtual void* mmap(size_t len, int prot, int flags, int fd,
                       off_t offset) = 0;  // MAP_FAILED on error
    virtual int munmap(void* addr, size_t len) = 0;
    virtual int tcgetattr(int fd, struct termios* t) = 0;
    virtual int tcsetattr(int fd, int actions, const struct termios* t) = 0;
    virtual int socket(int domain, int type, int protocol) = 0;
    virtual int bind(int fd, const struct sockaddr* addr, socklen_t len) = 0;
    virtual int getsockname(int fd, struct sockaddr* addr, socklen_t* len) = 0;
    virtual ssize_t sendto(int fd, const void* buf, size_t len, int flags,
                           const struct sockaddr* to, socklen_t to_len) = 0;
    virtual ssize_t recvfrom(int fd, void* buf, size_t len, int flags, struct sockaddr* from,
                             socklen_t* from_len) = 0;
    // Socket options; emulated kernels without sockets need not have them.
    virtual int setsockopt(int, int, int, const void*, socklen_t) { return -ENOPROTOOPT; }
    virtual int getsockopt(int, int, int, void*, socklen_t*) { return -ENOPROTOOPT; }
};

// The real kernel.
Sys& linux_sys();

// Writes a whole short string to a file (sysfs attributes). 0 or -errno.
int sys_write_file(Sys& sys, const char* path, const char* text);

}  // namespace suelo::hal
