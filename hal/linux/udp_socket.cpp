#include "hal/linux/udp_socket.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>

#include <cerrno>
#include <cstring>

#include "base/log.h"

namespace suelo::hal {
namespace {

sockaddr_in to_sockaddr(const Endpoint& e) {
    sockaddr_in sa{};
    sa.sin_family = AF_INET;
    sa.sin_port = htons(e.port);
    sa.sin_addr.s_addr = htonl(e.ipv4);
    return sa;
}

}  // namespace

UdpSocket::UdpSocket(Sys& sys) : sys_(sys) {}

UdpSocket::~UdpSocket() {
    if (fd_ >= 0) sys_.close(fd_);
}

int UdpSocket::open(const Endpoint& local, const Endpoint& peer) {
    if (fd_ >= 0) return -EBUSY;
    const int fd = sys_.socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK, 0);
    if (fd < 0) return fd;  // the caller reports it, with its key
    sockaddr_in sa = to_sockaddr(local);
    int r = sys_.bind(fd, reinterpret_cast<const sockaddr*>(&sa), sizeof sa);
    if (r < 0) {
        sys_.close(fd);
        return r;
    }
    socklen_t len = sizeof sa;
    if (sys_.getsockname(fd, reinterpret_cast<sockaddr*>(&sa), &len) == 0) {
        local_.ipv4 = ntohl(sa.sin_addr.s_addr);
        local_.port = ntohs(sa.sin_port);
    } else {
        local_ = local;
    }
    // A larger receive queue rides out a flood between two reads (the
    // default 208 KiB holds about 300 small datagrams); the kernel caps the
    // request at net.core.rmem_max, which is fine: best effort.
    const int want = kReceiveBuffer;
    sys_.setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &want, sizeof want);
    int got = 0;
    socklen_t got_len = sizeof got;
    if (sys_.getsockopt(fd, SOL_SOCKET, SO_RCVBUF, &got, &got_len) == 0) receive_buffer_ = got;
    peer_ = peer;
    fd_ = fd;
    return 0;
}

ssize_t UdpSocket::send(const uint8_t* buf, size_t len) {
    if (fd_ < 0) return -EBADF;
    const sockaddr_in sa = to_sockaddr(peer_);
    ssize_t n =
        sys_.sendto(fd_, buf, len, MSG_DONTWAIT, reinterpret_cast<const sockaddr*>(&sa), sizeof sa);
    // Nobody listening on loopback shows up as ECONNREFUSED on a later send;
    // that is normal for a telemetry stream nobody watches yet.
    if (n == -ECONNREFUSED) n = static_cast<ssize_t>(len);
    return n;
}

ssize_t UdpSocket::receive(uint8_t* buf, size_t len, Endpoint* from) {
    if (fd_ < 0) return -EBADF;
    sockaddr_in sa{};
    socklen_t sa_len = sizeof sa;
    const ssize_t n = sys_.recvfrom(fd_, buf, len, MSG_DONTWAIT | MSG_TRUNC,
                                    reinterpret_cast<sockaddr*>(&sa), &sa_len);
    if (n == -EWOULDBLOCK) return -EAGAIN;  // nothing waiting (the same value on Linux)
    if (n < 0) return n;
    if (from) {
        from->ipv4 = ntohl(sa.sin_addr.s_addr);
        from->port = ntohs(sa.sin_port);
    }
    if (static_cast<size_t>(n) > len) {  // MSG_TRUNC reports the real length
        truncated_.fetch_add(1);
        return static_cast<ssize_t>(len);
    }
    return n;
}

int UdpSocket::wait(int64_t timeout) {
    if (fd_ < 0) return -EBADF;
    pollfd p{fd_, POLLIN, 0};
    const int ms = timeout <= 0 ? 0 : static_cast<int>((timeout + 999999) / 1000000);
    const int r = sys_.poll(&p, 1, ms);
    if (r < 0) return r == -EINTR ? 0 : r;
    return r > 0 ? 1 : 0;
}

}  // namespace suelo::hal
