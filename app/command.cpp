#include "app/command.h"

#include <cmath>
#include <cstdio>

#include "app/number_arg.h"
#include "base/durable_file.h"
#include "base/log.h"

namespace suelo {

// A number of seconds, 0 or more; more than 0.
bool parse_nonnegative(const char* text, double& out) {
    return parse_real(text, 0, HUGE_VAL, out);
}
bool parse_seconds(const char* text, double& out) {
    return parse_nonnegative(text, out) && out > 0;
}

int usage_error(const Command& c, const char* fmt, const char* arg) {
    std::fprintf(stderr, "suelo %s: ", c.name);
    std::fprintf(stderr, fmt, arg);
    std::fprintf(stderr, "\nusage: suelo %s %s\n", c.name, c.usage);
    std::fprintf(stderr, "Try 'suelo %s --help'.\n", c.name);
    return kExitUsage;
}

// A command's output files, checked before its work starts: none an empty
// path, no two the same (one would overwrite the other): usage errors;
// each absent or a regular file, never a directory, FIFO or device
// (base/durable_file.h): a failure. 0, or the exit code, printed.
int check_outputs(const Command& c,
                  std::initializer_list<std::pair<const char*, const char*>> files) {
    for (auto a = files.begin(); a != files.end(); ++a) {
        if (!a->second) continue;
        if (*a->second == '\0') {
            std::fprintf(stderr, "suelo %s: %s: an empty path\n", c.name, a->first);
            return kExitUsage;
        }
        for (auto b = a + 1; b != files.end(); ++b)
            if (b->second && same_output(a->second, b->second)) {
                std::fprintf(stderr, "suelo %s: %s and %s are the same file '%s'\n", c.name,
                             a->first, b->first, a->second);
                return kExitUsage;
            }
    }
    for (const auto& f : files) {
        std::string why;
        if (f.second && !check_output_path(f.second, why)) {
            std::fprintf(stderr, "suelo %s: %s %s\n", c.name, f.first, why.c_str());
            return kExitFailure;
        }
    }
    return 0;
}

// An output directory (--record, --out DIR), checked the same way: absent
// or a directory. 0, or the exit code, printed.
int check_output_dir(const Command& c, const char* option, const char* path) {
    std::string why;
    if (!path || check_output_directory(path, why)) return 0;
    std::fprintf(stderr, "suelo %s: %s %s\n", c.name, option, why.c_str());
    return path[0] == '\0' ? kExitUsage : kExitFailure;
}

void print_help(const Command& c) {
    std::printf("usage: suelo %s %s\n\n%s\n", c.name, c.usage, c.summary);
}

// Loads the defaults, then FILE when given; prints every error. Returns true
// when the configuration is usable.
bool load_config(const char* file, Config& cfg) {
    std::vector<ConfigError> errors;
    bool ok = true;
    if (file) ok = load_config_file(file, cfg, errors);
    ok = validate_config(cfg, errors) && ok;
    for (const auto& e : errors)
        std::fprintf(stderr, "%s\n", e.str().c_str());
    if (ok) {
        log::Level level;
        if (log::parse_level(cfg.log.level.c_str(), level)) log::set_level(level);
    }
    return ok;
}

// The configuration written back whole to `file` (firmware/config's
// writer: every key, documented, durably). The exit code, printed.
int save_config_file(const Command& c, const Config& cfg, const char* file) {
    std::string error;
    if (!save_config(cfg, file, error)) {
        std::fprintf(stderr, "suelo %s: %s\n", c.name, error.c_str());
        return kExitFailure;
    }
    std::printf("saved to %s\n", file);
    return kExitOk;
}

namespace {

// Every command's options; `allowed` (per command) says which it takes.
const option kCommonOptions[] = {
    {"help", no_argument, nullptr, 'h'},
    {"config", required_argument, nullptr, 'c'},
    {"print", no_argument, nullptr, 'p'},
    {"save", no_argument, nullptr, 'Y'},
    {"realtime", no_argument, nullptr, 'r'},
    {"vision-only", no_argument, nullptr, 'v'},
    {"trajectory", required_argument, nullptr, 't'},
    {"route", required_argument, nullptr, 'R'},
    {"plot", required_argument, nullptr, 'P'},
    {"frame", required_argument, nullptr, 'F'},
    {"patch", required_argument, nullptr, 'X'},
    {"out", required_argument, nullptr, 'o'},
    {"duration", required_argument, nullptr, 'D'},
    {"truth", required_argument, nullptr, 'T'},
    {"record", required_argument, nullptr, 'W'},
    {"stdout", no_argument, nullptr, 'S'},
    {"laps", required_argument, nullptr, 'L'},
    {"from", required_argument, nullptr, 'f'},
    {"until", required_argument, nullptr, 'u'},
    {"map", required_argument, nullptr, 'M'},
    {"map-out", required_argument, nullptr, 'O'},
    {"map-trajectory", required_argument, nullptr, 'J'},
    {"frames", required_argument, nullptr, 'N'},
    {"patches", required_argument, nullptr, 'Q'},
    {"seed", required_argument, nullptr, 's'},
    {"paths", no_argument, nullptr, 'A'},
    {nullptr, 0, nullptr, 0},
};

// The options that store their value, and the flags, by getopt code.
const std::pair<int, const char * CommonOptions::*> kValueOptions[] = {
    {'c', &CommonOptions::config},   {'t', &CommonOptions::trajectory},
    {'D', &CommonOptions::duration}, {'T', &CommonOptions::truth},
    {'W', &CommonOptions::record},   {'R', &CommonOptions::route},
    {'P', &CommonOptions::plot},     {'F', &CommonOptions::frame},
    {'X', &CommonOptions::patch},    {'o', &CommonOptions::out},
    {'L', &CommonOptions::laps},     {'f', &CommonOptions::from},
    {'u', &CommonOptions::until},    {'M', &CommonOptions::map_in},
    {'O', &CommonOptions::map_out},  {'J', &CommonOptions::map_trajectory},
    {'N', &CommonOptions::frames},   {'Q', &CommonOptions::patches},
    {'s', &CommonOptions::seed},
};
const std::pair<int, bool CommonOptions::*> kFlagOptions[] = {
    {'p', &CommonOptions::print},     {'Y', &CommonOptions::save},
    {'r', &CommonOptions::realtime},  {'v', &CommonOptions::vision_only},
    {'S', &CommonOptions::to_stdout}, {'A', &CommonOptions::paths},
};

void take_common_option(int ch, const char* arg, CommonOptions& o) {
    for (const auto& v : kValueOptions)
        if (v.first == ch) o.*v.second = arg;
    for (const auto& f : kFlagOptions)
        if (f.first == ch) o.*f.second = true;
}

}  // namespace

int parse_options(int argc, char** argv, const Command& c, const char* allowed, CommonOptions& o) {
    const int r = scan_options(argc, argv, c, kCommonOptions, ":hc:", allowed,
                               [&](int ch, const char* arg) -> std::string {
                                   take_common_option(ch, arg, o);
                                   return "";
                               });
    if (r >= 0) return r;
    for (int i = optind; i < argc; ++i)
        o.positional.push_back(argv[i]);
    return -1;
}

MapOptions map_options(const CommonOptions& o) {
    MapOptions m;
    if (o.map_in) m.in = o.map_in;
    if (o.map_out) m.out = o.map_out;
    if (o.map_trajectory) m.trajectory = o.map_trajectory;
    return m;
}

}  // namespace suelo
