// Which web pages may open the station's drive WebSocket. A browser lets
// any page it shows open a WebSocket to any address, the laptop's loopback
// included, and says where the page came from only in the Origin header:
// so the station accepts the origins it serves its own page on, the ones
// --allow-origin names, and nothing else; no Origin at all (not a browser,
// or one hiding it) is refused too. The origins are a fixed list of
// addresses, never "whatever the Host header says": a DNS-rebinding page
// (evil.example resolving to 127.0.0.1) sends a matching Host.
#pragma once

#include <string>
#include <vector>

namespace suelo::station {

class OriginPolicy {
  public:
    // The page as served on `host` (an IPv4 address) and `port`; a loopback
    // address also as localhost and 127.0.0.1, which reach the same socket.
    void add_served(const std::string& host, int port);
    // --allow-origin: false with the reason when `origin` is not one
    // (scheme http or https, a host, an optional port, nothing after).
    bool allow(const std::string& origin, std::string& error);
    // `origin`: the header's value, nullptr when there was none.
    bool accepts(const char* origin) const;
    const std::vector<std::string>& origins() const { return origins_; }

  private:
    void add(const std::string& origin);
    std::vector<std::string> origins_;
};

// `origin` in the form browsers send (lower case, no default port, no
// trailing slash), or "" when it is not scheme://host[:port].
std::string normalize_origin(const std::string& origin);

}  // namespace suelo::station
