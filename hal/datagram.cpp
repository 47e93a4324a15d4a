#include "hal/datagram.h"

#include <arpa/inet.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

namespace suelo::hal {

namespace {

int parse(const char* text, uint16_t default_port, long min_port, Endpoint& out) {
    if (text == nullptr) return -EINVAL;
    char host[64];
    const char* colon = std::strrchr(text, ':');
    const size_t host_len = colon ? static_cast<size_t>(colon - text) : std::strlen(text);
    if (host_len == 0 || host_len >= sizeof host) return -EINVAL;
    std::memcpy(host, text, host_len);
    host[host_len] = '\0';
    in_addr addr{};
    if (inet_pton(AF_INET, host, &addr) != 1) return -EINVAL;
    long port = default_port;
    if (colon) {
        char* end = nullptr;
        errno = 0;
        port = std::strtol(colon + 1, &end, 10);
        if (errno != 0 || end == colon + 1 || *end != '\0' || port < min_port || port > 65535)
            return -EINVAL;
    }
    out.ipv4 = ntohl(addr.s_addr);
    out.port = static_cast<uint16_t>(port);
    return 0;
}

}  // namespace

int parse_endpoint(const char* text, uint16_t default_port, Endpoint& out) {
    return parse(text, default_port, 1, out);
}

int parse_bind_endpoint(const char* text, Endpoint& out) {
    return parse(text, 0, 0, out);
}

}  // namespace suelo::hal
