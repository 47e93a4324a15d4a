#include "station/page_message.h"

#include <cmath>

#include "station/bounded_json.h"

namespace suelo::station {
namespace {

using json = nlohmann::json;

// A frame is flat: depth 1, a handful of values.
constexpr JsonBounds kPageBounds{kMaxPageMessageBytes, 1, 16};

// One drive axis: there, a finite number within [-1, 1].
bool read_axis(const json& j, const char* key, double& out, std::string& error) {
    const auto it = j.find(key);
    if (it == j.end()) return error = std::string("drive without \"") + key + "\"", false;
    if (!it->is_number())
        return error = std::string("\"") + key + "\" is " + it->type_name() + ", not a number",
               false;
    out = it->get<double>();
    if (!std::isfinite(out) || out < -1 || out > 1)
        return error = std::string("\"") + key + "\" outside -1..1", false;
    return true;
}

// Every key of `j` is one of `keys` (a frame with more is not one we know).
bool only_keys(const json& j, std::initializer_list<const char*> keys, std::string& error) {
    for (const auto& item : j.items()) {
        bool known = false;
        for (const char* k : keys)
            known = known || item.key() == k;
        if (!known) return error = "unknown key \"" + item.key() + "\"", false;
    }
    return true;
}

}  // namespace

bool parse_page_message(const char* data, size_t len, PageCommand& out, std::string& error) {
    json j;
    if (!parse_bounded_json(data, len, kPageBounds, j, error)) return false;
    if (!j.is_object())
        return error = std::string("a JSON ") + j.type_name() + ", not an object", false;
    const auto type = j.find("type");
    if (type == j.end() || !type->is_string()) return error = "no \"type\" string", false;
    const std::string& name = type->get_ref<const std::string&>();
    PageCommand c;
    if (name == "stop") {
        if (!only_keys(j, {"type"}, error)) return false;
        c.kind = PageCommand::Kind::kStop;
    } else if (name == "drive") {
        if (!only_keys(j, {"type", "x", "r"}, error) || !read_axis(j, "x", c.x, error) ||
            !read_axis(j, "r", c.r, error))
            return false;
        c.kind = PageCommand::Kind::kDrive;
    } else {
        return error = "unknown type", false;
    }
    out = c;
    return true;
}

int16_t manual_control_axis(double fraction) {
    const double f = std::isfinite(fraction) ? std::fmin(1.0, std::fmax(-1.0, fraction)) : 0.0;
    return static_cast<int16_t>(std::lround(1000 * f));
}

}  // namespace suelo::station
