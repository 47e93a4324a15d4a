#include "app/number_arg.h"

#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <string>

namespace suelo {

bool parse_real(const char* text, double lo, double hi, double& out) {
    char* end = nullptr;
    out = std::strtod(text, &end);
    return *text != '\0' && *end == '\0' && std::isfinite(out) && out >= lo && out <= hi;
}

bool parse_whole(const char* text, long long lo, long long hi, long long& out) {
    char* end = nullptr;
    errno = 0;
    out = std::strtoll(text, &end, 10);
    return *text != '\0' && *end == '\0' && errno == 0 && out >= lo && out <= hi;
}

// sscanf's %d would overflow silently.
bool parse_int_pair(const char* text, int& x, int& y) {
    const char* comma = std::strchr(text, ',');
    if (!comma) return false;
    const std::string first(text, comma);
    long long a = 0, b = 0;
    if (!parse_whole(first.c_str(), INT_MIN, INT_MAX, a) ||
        !parse_whole(comma + 1, INT_MIN, INT_MAX, b))
        return false;
    x = static_cast<int>(a);
    y = static_cast<int>(b);
    return true;
}

}  // namespace suelo
