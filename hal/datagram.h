// Datagram socket (UDP): telemetry out, drive commands in. Never blocks.
#pragma once

#include <sys/types.h>

#include <cstddef>
#include <cstdint>

namespace suelo::hal {

struct Endpoint {
    uint32_t ipv4 = 0;  // host byte order
    uint16_t port = 0;
    bool operator==(const Endpoint& o) const { return ipv4 == o.ipv4 && port == o.port; }
};

// Parses "a.b.c.d:port" or "a.b.c.d" (with default_port). Returns 0 or -EINVAL.
int parse_endpoint(const char* text, uint16_t default_port, Endpoint& out);
// The same for a local address to bind: port 0 (or none) = any free port.
int parse_bind_endpoint(const char* text, Endpoint& out);

class Datagram {
  public:
    virtual ~Datagram() = default;
    // Sends one datagram to the configured peer. Returns bytes sent or a
    // negative errno (-EAGAIN when the socket buffer is full).
    virtual ssize_t send(const uint8_t* buf, size_t len) = 0;
    // Receives one waiting datagram: its length (0 for an empty datagram,
    // which UDP allows), -EAGAIN when none is waiting, or another negative
    // errno. A datagram longer than len is truncated and counted.
    virtual ssize_t receive(uint8_t* buf, size_t len, Endpoint* from) = 0;
    // Waits up to `timeout` (ns) for a datagram to arrive: 1 when one is
    // waiting, 0 on timeout, or a negative errno. For a receiving thread of
    // its own; the default (fakes) does not wait.
    virtual int wait(int64_t timeout) {
        (void)timeout;
        return 0;
    }
};

}  // namespace suelo::hal
