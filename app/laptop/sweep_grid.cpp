#include "app/laptop/sweep_grid.h"

#include <set>

namespace suelo {
namespace {

std::vector<std::string> split(const std::string& s, char sep) {
    std::vector<std::string> parts;
    size_t from = 0;
    for (;;) {
        const size_t at = s.find(sep, from);
        parts.push_back(s.substr(from, at == std::string::npos ? std::string::npos : at - from));
        if (at == std::string::npos) return parts;
        from = at + 1;
    }
}

// "[section]\nname = value\n" for each key: the settings as a config file.
std::string as_ini(const std::vector<std::string>& keys, const std::vector<std::string>& values) {
    std::string ini;
    for (size_t i = 0; i < keys.size(); ++i) {
        const size_t dot = keys[i].find('.');
        ini += "[" + keys[i].substr(0, dot) + "]\n" + keys[i].substr(dot + 1) + " = " + values[i] +
               "\n";
    }
    return ini;
}

// Applies the settings over `cfg`; "" or the errors, "key: reason; ...".
std::string apply_settings(const std::vector<std::string>& keys,
                           const std::vector<std::string>& values, Config& cfg) {
    std::vector<ConfigError> errors;
    load_config_string(as_ini(keys, values), "--set", cfg, errors);
    std::string why;
    for (const ConfigError& e : errors)
        why += (why.empty() ? "" : "; ") + e.key + ": " + e.reason;
    return why;
}

bool known_key(const std::string& key) {
    for (const ConfigKey& k : config_keys())
        if (key == std::string(k.section) + "." + k.name) return true;
    return false;
}

// "" or what is wrong with one step's values (each tried on the defaults),
// "key: reason".
std::string check_step(const std::vector<std::string>& keys, const std::vector<std::string>& step,
                       const std::string& keys_text, const std::string& text) {
    if (step.size() != keys.size())
        return keys_text + ": '" + text + "' has " + std::to_string(step.size()) + " values for " +
               std::to_string(keys.size()) + " keys (separate them with ':')";
    for (const std::string& v : step)
        if (v.find('\n') != std::string::npos)
            return keys_text + ": a value may not hold a newline";
    Config scratch;
    return apply_settings(keys, step, scratch);
}

}  // namespace

std::string parse_sweep_axis(const std::string& arg, SweepAxis& out) {
    out = SweepAxis{};
    const size_t eq = arg.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == arg.size())
        return "--set '" + arg + "' is not KEY=V1,V2,... (or KEY1:KEY2=A1:A2,B1:B2,...)";
    out.keys = split(arg.substr(0, eq), ':');
    for (const std::string& k : out.keys)
        if (!known_key(k))
            return "--set: '" + k + "' is not a configuration key (suelo config --print)";
    const bool tied = out.keys.size() > 1;
    for (const std::string& text : split(arg.substr(eq + 1), ',')) {
        const std::vector<std::string> step = tied ? split(text, ':') : std::vector{text};
        const std::string why = check_step(out.keys, step, arg.substr(0, eq), text);
        if (!why.empty()) return "--set " + why;
        out.steps.push_back(step);
    }
    return "";
}

std::string check_sweep_axes(const std::vector<SweepAxis>& axes) {
    std::set<std::string> seen;
    for (const SweepAxis& a : axes)
        for (const std::string& k : a.keys)
            if (!seen.insert(k).second) return "--set: " + k + " is set by two --set options";
    return "";
}

std::vector<SweepAxis> default_sweep_axes() {
    SweepAxis area{{"vo.patch_size", "vo.search_area"},
                   {{"24", "52"}, {"32", "60"}, {"40", "60"}, {"64", "80"}}};
    SweepAxis theta{{"vo.min_edge_pixels"}, {{"8"}, {"16"}, {"24"}}};
    return {area, theta};
}

std::vector<std::string> sweep_keys(const std::vector<SweepAxis>& axes) {
    std::vector<std::string> keys;
    for (const SweepAxis& a : axes)
        keys.insert(keys.end(), a.keys.begin(), a.keys.end());
    return keys;
}

std::vector<SweepCell> sweep_cells(const Config& base, const std::vector<SweepAxis>& axes) {
    size_t count = 1;
    for (const SweepAxis& a : axes)
        count *= a.steps.size();
    const std::vector<std::string> keys = sweep_keys(axes);
    std::vector<SweepCell> cells;
    for (size_t n = 0; n < count; ++n) {
        SweepCell cell;
        for (size_t a = 0; a < axes.size(); ++a) {
            const std::vector<std::string>& step = axes[a].steps[axis_step(axes, a, n)];
            cell.values.insert(cell.values.end(), step.begin(), step.end());
        }
        cell.cfg = base;
        cell.skipped = apply_settings(keys, cell.values, cell.cfg);
        std::vector<ConfigError> errors;
        if (cell.skipped.empty() && !validate_config(cell.cfg, errors))
            for (const ConfigError& e : errors)
                cell.skipped += (cell.skipped.empty() ? "" : "; ") + e.key + ": " + e.reason;
        cells.push_back(cell);
    }
    return cells;
}

size_t axis_step(const std::vector<SweepAxis>& axes, size_t axis, size_t cell) {
    for (size_t a = 0; a < axis; ++a)
        cell /= axes[a].steps.size();
    return cell % axes[axis].steps.size();
}

std::string describe_cell(const std::vector<std::string>& keys, const SweepCell& cell) {
    std::string s;
    for (size_t i = 0; i < keys.size(); ++i)
        s += (i ? " " : "") + keys[i] + "=" + cell.values[i];
    return s;
}

}  // namespace suelo
