#include "hal/linux/serial_termios.h"

#include <fcntl.h>

#include <cerrno>
#include <cstring>

#include "base/log.h"

namespace suelo::hal {

speed_t baud_to_speed(unsigned baud) {
    switch (baud) {
        case 9600:
            return B9600;
        case 19200:
            return B19200;
        case 38400:
            return B38400;
        case 57600:
            return B57600;
        case 115200:
            return B115200;
        case 230400:
            return B230400;
        case 460800:
            return B460800;
        case 921600:
            return B921600;
        default:
            return 0;
    }
}

TermiosSerial::TermiosSerial(Sys& sys, std::string path, unsigned baud)
    : sys_(sys), path_(std::move(path)), baud_(baud) {}

TermiosSerial::~TermiosSerial() {
    if (fd_ >= 0) sys_.close(fd_);
}

int TermiosSerial::open() {
    if (fd_ >= 0) return 0;
    const speed_t speed = baud_to_speed(baud_);
    if (speed == 0) {
        LOG_ERROR("serial", "%s: unsupported baud rate %u", path_.c_str(), baud_);
        return -EINVAL;
    }
    const int fd = sys_.open(path_.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK);
    if (fd < 0) return fd;  // the caller reports it, with its key
    termios t{};
    int r = sys_.tcgetattr(fd, &t);
    if (r == 0) {
        cfmakeraw(&t);
        t.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | PARENB | CRTSCTS);
        t.c_cflag |= CLOCAL | CREAD | CS8;
        t.c_cc[VMIN] = 0;
        t.c_cc[VTIME] = 0;
        cfsetispeed(&t, speed);
        cfsetospeed(&t, speed);
        r = sys_.tcsetattr(fd, TCSANOW, &t);
    }
    if (r < 0) {
        LOG_ERROR("serial", "%s: cannot configure (not a tty?): %s", path_.c_str(),
                  std::strerror(-r));
        sys_.close(fd);
        return r;
    }
    fd_ = fd;
    return 0;
}

ssize_t TermiosSerial::read(uint8_t* buf, size_t len) {
    if (fd_ < 0) return -EBADF;
    const ssize_t n = sys_.read(fd_, buf, len);
    return n == -EAGAIN ? 0 : n;
}

ssize_t TermiosSerial::write(const uint8_t* buf, size_t len) {
    if (fd_ < 0) return -EBADF;
    const ssize_t n = sys_.write(fd_, buf, len);
    return n == -EAGAIN ? 0 : n;
}

}  // namespace suelo::hal
