// A non-blocking UDP socket bound to a local endpoint, sending to one peer.
#pragma once

#include <atomic>

#include "hal/datagram.h"
#include "hal/linux/sys.h"

namespace suelo::hal {

class UdpSocket final : public Datagram {
  public:
    static constexpr int kReceiveBuffer = 4 << 20;  // asked for; capped by rmem_max

    explicit UdpSocket(Sys& sys);
    ~UdpSocket() override;
    UdpSocket(const UdpSocket&) = delete;
    UdpSocket& operator=(const UdpSocket&) = delete;

    // local.port 0 picks an ephemeral port. 0 or a negative errno (logged).
    int open(const Endpoint& local, const Endpoint& peer);
    ssize_t send(const uint8_t* buf, size_t len) override;
    ssize_t receive(uint8_t* buf, size_t len, Endpoint* from) override;
    int wait(int64_t timeout) override;
    // Where send() goes from now on (e.g. a peer learnt from what arrives).
    void set_peer(const Endpoint& peer) { peer_ = peer; }
    // The bound local endpoint (after open).
    Endpoint local() const { return local_; }
    uint64_t truncated() const { return truncated_.load(); }
    // SO_RCVBUF as granted (the kernel doubles the request for its
    // bookkeeping), 0 when unknown.
    int receive_buffer() const { return receive_buffer_; }

  private:
    Sys& sys_;
    int fd_ = -1;
    Endpoint local_{};
    Endpoint peer_{};
    int receive_buffer_ = 0;
    std::atomic<uint64_t> truncated_{0};
};

}  // namespace suelo::hal
