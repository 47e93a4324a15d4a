#include "station/origin_policy.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>

namespace suelo::station {
namespace {

bool host_char(char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '_';
}

// "" or the port's digits without leading zeros, when 1..65535.
std::string port_of(const std::string& digits) {
    if (digits.empty() || digits.size() > 5 ||
        !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }))
        return "";
    const long p = std::strtol(digits.c_str(), nullptr, 10);
    return p >= 1 && p <= 65535 ? std::to_string(p) : "";
}

}  // namespace

std::string normalize_origin(const std::string& origin) {
    std::string s = origin;
    std::transform(s.begin(), s.end(), s.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (!s.empty() && s.back() == '/') s.pop_back();
    const size_t sep = s.find("://");
    if (sep == std::string::npos) return "";
    const std::string scheme = s.substr(0, sep);
    if (scheme != "http" && scheme != "https") return "";
    std::string host = s.substr(sep + 3), port;
    if (const size_t colon = host.find(':'); colon != std::string::npos) {
        port = port_of(host.substr(colon + 1));
        if (port.empty()) return "";
        host.resize(colon);
    }
    if (host.empty() || !std::all_of(host.begin(), host.end(), host_char)) return "";
    const bool default_port =
        (scheme == "http" && port == "80") || (scheme == "https" && port == "443");
    return scheme + "://" + host + (port.empty() || default_port ? "" : ":" + port);
}

void OriginPolicy::add(const std::string& origin) {
    if (std::find(origins_.begin(), origins_.end(), origin) == origins_.end())
        origins_.push_back(origin);
}

void OriginPolicy::add_served(const std::string& host, int port) {
    const std::string p = ":" + std::to_string(port);
    add(normalize_origin("http://" + host + p));
    if (host == "127.0.0.1") {
        add(normalize_origin("http://127.0.0.1" + p));
        add(normalize_origin("http://localhost" + p));
    }
}

bool OriginPolicy::allow(const std::string& origin, std::string& error) {
    const std::string o = normalize_origin(origin);
    if (o.empty()) {
        error = "'" + origin + "' is not an origin (http://HOST[:PORT] or https://...)";
        return false;
    }
    add(o);
    return true;
}

bool OriginPolicy::accepts(const char* origin) const {
    if (!origin) return false;
    const std::string o = normalize_origin(origin);
    return !o.empty() && std::find(origins_.begin(), origins_.end(), o) != origins_.end();
}

}  // namespace suelo::station
