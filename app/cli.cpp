#include "app/cli.h"

#include <getopt.h>

#include <climits>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "app/calibrate.h"
#include "app/error_surface.h"
#include "app/mosaic_runner.h"
#include "app/number_arg.h"
#include "app/optimizers.h"
#include "app/replay_runner.h"
#include "app/run_robot.h"
#include "app/sim_runner.h"
#include "app/sweep.h"
#include "app/sweep_report.h"
#include "base/durable_file.h"
#include "base/log.h"
#include "firmware/config/config.h"
#include "protocol/signing_key.h"
#ifdef SUELO_HAVE_STATION
#include "station/station.h"
#endif
#include "dataset/euroc_dataset.h"
#include "fusion/mag_calibration.h"

namespace suelo {
namespace {

struct Command {
    const char* name;
    const char* summary;
    const char* usage;  // options, one per line
    int (*handler)(int argc, char** argv, const Command& self);
};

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

// The getopt loop of every command: -h/--help prints the command's help; an
// option unknown, not in `allowed` (nullptr: any of longopts) or without
// its value is a usage error; `take(ch, optarg)` stores each other one and
// returns "" or what is wrong with its value. Returns -1 to go on (optind
// at the first argument), or an exit code.
template <typename Take>
int scan_options(int argc, char** argv, const Command& c, const option* longopts,
                 const char* shortopts, const char* allowed, Take take) {
    optind = 1;
    opterr = 0;
    for (;;) {
        int idx = 0;
        const int ch = getopt_long(argc, argv, shortopts, longopts, &idx);
        if (ch == -1) return -1;
        if (ch == 'h') {
            print_help(c);
            return kExitOk;
        }
        if (ch == '?' || ch == ':' || (allowed && !std::strchr(allowed, ch))) {
            // An option this command does not take, with its value as the
            // next argument: name the option, not the value.
            const bool value_next = optarg && optind >= 2 && argv[optind - 1] == optarg;
            return usage_error(c, ch == ':' ? "option '%s' needs a value" : "unknown option '%s'",
                               argv[optind - (value_next ? 2 : 1)]);
        }
        const std::string why = take(ch, optarg);
        if (!why.empty()) return usage_error(c, "%s", why.c_str());
    }
}

// Parses the options shared by every command. Unknown options are usage
// errors. Returns -1 to go on, or an exit code.
struct CommonOptions {
    const char* config = nullptr;
    bool print = false;
    bool save = false;  // --save: the configuration written back
    bool realtime = false;
    bool vision_only = false;
    const char* trajectory = nullptr;
    const char* route = nullptr;
    const char* plot = nullptr;
    const char* frame = nullptr;
    const char* patch = nullptr;
    const char* out = nullptr;
    const char* duration = nullptr;
    const char* truth = nullptr;
    const char* record = nullptr;
    bool to_stdout = false;
    const char* laps = nullptr;            // --laps
    const char* from = nullptr;            // --from
    const char* until = nullptr;           // --until
    const char* map_in = nullptr;          // --map
    const char* map_out = nullptr;         // --map-out
    const char* map_trajectory = nullptr;  // --map-trajectory
    const char* frames = nullptr;
    const char* patches = nullptr;
    const char* seed = nullptr;
    bool paths = false;
    std::vector<const char*> positional;
};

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

int cmd_config(int argc, char** argv, const Command& c) {
    CommonOptions o;
    const int r = parse_options(argc, argv, c, "cpY", o);
    if (r >= 0) return r;
    if (!o.positional.empty()) return usage_error(c, "unexpected argument '%s'", o.positional[0]);
    if (o.save && !o.config) return usage_error(c, "%s", "--save needs --config FILE to write to");
    Config cfg;
    if (!load_config(o.config, cfg)) return kExitFailure;
    // The key file as suelo run and sim load it (on the robot, the check
    // tells a bad key before the service starts).
    if (!cfg.telemetry.signing_key_file.empty()) {
        mavlink::SigningKey key;
        std::string error;
        if (load_signing_key(cfg.telemetry.signing_key_file, key, error) < 0) {
            std::fprintf(stderr, "%s: telemetry.signing_key_file: %s\n",
                         o.config ? o.config : "defaults", error.c_str());
            return kExitFailure;
        }
    }
    if (o.print) {
        print_config(cfg, stdout);
    } else {
        std::printf("%s: configuration is valid\n", o.config ? o.config : "defaults");
    }
    return o.save ? save_config_file(c, cfg, o.config) : kExitOk;
}

MapOptions map_options(const CommonOptions& o) {
    MapOptions m;
    if (o.map_in) m.in = o.map_in;
    if (o.map_out) m.out = o.map_out;
    if (o.map_trajectory) m.trajectory = o.map_trajectory;
    return m;
}

int cmd_run(int argc, char** argv, const Command& c) {
    CommonOptions o;
    const int r = parse_options(argc, argv, c, "ctDMO", o);
    if (r >= 0) return r;
    if (!o.positional.empty()) return usage_error(c, "unexpected argument '%s'", o.positional[0]);
    if (const int d = check_outputs(c, {{"--trajectory", o.trajectory}, {"--map-out", o.map_out}});
        d != 0)
        return d;
    RunOptions ro;
    ro.trajectory = o.trajectory;
    ro.map = map_options(o);
    if (o.duration && !parse_seconds(o.duration, ro.duration_s))
        return usage_error(c, "--duration '%s' is not a positive number of seconds", o.duration);
    Config cfg;
    if (!load_config(o.config, cfg)) return kExitFailure;
    return run_robot(cfg, ro) == 0 ? kExitOk : kExitFailure;
}

#ifdef SUELO_HAVE_STATION
// One of the station's options into `so`; "" or what is wrong with it.
std::string take_station_option(int ch, const char* arg, station::StationOptions& so) {
    double v = 0;
    switch (ch) {
        case 'l':
            so.listen = arg;
            break;
        case 'H':
            so.http = arg;
            break;
        case 'r':
            so.robot = arg;
            break;
        case 's':
            so.serial = arg;
            break;
        case 'b':
            if (!parse_real(arg, 9600, 921600, v)) return std::string("--baud '") + arg + "'";
            so.baud = static_cast<int>(v);
            break;
        case 'k':
            so.key_file = arg;
            break;
        case 'T':
            if (!parse_real(arg, 1, 255, v)) return std::string("--target-system '") + arg + "'";
            so.target_system = static_cast<int>(v);
            break;
        case 't':
            so.record_tum = arg;
            break;
        case 'S':
            so.record_status = arg;
            break;
        case 'M':
            so.mosaic = arg;
            break;
        case 'A':
            so.allow_origins.push_back(arg);
            break;
        case 'D':
            if (!parse_real(arg, 0.001, 1e7, v))
                return std::string("--duration '") + arg + "' is not a positive number";
            so.duration_s = v;
            break;
    }
    return "";
}

int cmd_station(int argc, char** argv, const Command& c) {
    static const option kLong[] = {
        {"help", no_argument, nullptr, 'h'},
        {"listen", required_argument, nullptr, 'l'},
        {"http", required_argument, nullptr, 'H'},
        {"robot", required_argument, nullptr, 'r'},
        {"serial", required_argument, nullptr, 's'},
        {"baud", required_argument, nullptr, 'b'},
        {"key", required_argument, nullptr, 'k'},
        {"target-system", required_argument, nullptr, 'T'},
        {"record-tum", required_argument, nullptr, 't'},
        {"record-status", required_argument, nullptr, 'S'},
        {"duration", required_argument, nullptr, 'D'},
        {"mosaic", required_argument, nullptr, 'M'},
        {"allow-origin", required_argument, nullptr, 'A'},
        {nullptr, 0, nullptr, 0},
    };
    station::StationOptions so;
    const int r = scan_options(
        argc, argv, c, kLong, ":h", nullptr,
        [&](int ch, const char* arg) -> std::string { return take_station_option(ch, arg, so); });
    if (r >= 0) return r;
    if (optind < argc) return usage_error(c, "unexpected argument '%s'", argv[optind]);
    return station::run_station(so) == 0 ? kExitOk : kExitFailure;
}
#endif

int cmd_record(int argc, char** argv, const Command& c) {
    CommonOptions o;
    const int r = parse_options(argc, argv, c, "cotD", o);
    if (r >= 0) return r;
    if (!o.positional.empty()) return usage_error(c, "unexpected argument '%s'", o.positional[0]);
    if (!o.out) return usage_error(c, "%s", "--out DIR is required");
    if (const int d = check_output_dir(c, "--out", o.out); d != 0) return d;
    if (const int d = check_outputs(c, {{"--trajectory", o.trajectory}}); d != 0) return d;
    RunOptions ro;
    ro.record = o.out;
    ro.trajectory = o.trajectory;
    if (o.duration && !parse_seconds(o.duration, ro.duration_s))
        return usage_error(c, "--duration '%s' is not a positive number of seconds", o.duration);
    Config cfg;
    if (!load_config(o.config, cfg)) return kExitFailure;
    return run_robot(cfg, ro) == 0 ? kExitOk : kExitFailure;
}

int cmd_motors_off(int argc, char** argv, const Command& c) {
    CommonOptions o;
    const int r = parse_options(argc, argv, c, "c", o);
    if (r >= 0) return r;
    if (!o.positional.empty()) return usage_error(c, "unexpected argument '%s'", o.positional[0]);
    Config cfg;
    if (!load_config(o.config, cfg)) return kExitFailure;
    return motors_off(cfg) == 0 ? kExitOk : kExitFailure;
}

int cmd_keygen(int argc, char** argv, const Command& c) {
    CommonOptions o;
    const int r = parse_options(argc, argv, c, "", o);
    if (r >= 0) return r;
    if (o.positional.size() != 1) return usage_error(c, "%s", "expects one KEY_FILE to create");
    std::string error;
    if (create_signing_key(o.positional[0], error) < 0) {
        std::fprintf(stderr, "suelo keygen: %s\n", error.c_str());
        return kExitFailure;
    }
    std::printf(
        "wrote a new MAVLink signing key to %s (mode 0600)\n"
        "copy it to the robot and the station; set telemetry.signing_key_file to it\n",
        o.positional[0]);
    return kExitOk;
}

// --from / --until: the part of the recording replayed. 0, or the usage error.
int replay_window(const CommonOptions& o, const Command& c, ReplayOptions& ro) {
    if (o.from && !parse_nonnegative(o.from, ro.from_s))
        return usage_error(c, "--from '%s' is not a number of seconds, 0 or more", o.from);
    if (o.until && !parse_seconds(o.until, ro.until_s))
        return usage_error(c, "--until '%s' is not a positive number of seconds", o.until);
    if (o.until && ro.until_s <= ro.from_s)
        return usage_error(c, "--until '%s' is not after --from", o.until);
    return 0;
}

int cmd_replay(int argc, char** argv, const Command& c) {
    CommonOptions o;
    const int r = parse_options(argc, argv, c, "ctrvPMOJfu", o);
    if (r >= 0) return r;
    if (o.positional.size() != 1) return usage_error(c, "%s", "expects one DATASET directory");
    if (!o.trajectory) return usage_error(c, "%s", "--trajectory OUT.tum is required");
    if (const int d = check_outputs(c, {{"--trajectory", o.trajectory},
                                        {"--map-out", o.map_out},
                                        {"--map-trajectory", o.map_trajectory},
                                        {"--plot", o.plot}});
        d != 0)
        return d;
    ReplayOptions ro;
    if (const int w = replay_window(o, c, ro); w != 0) return w;
    Config cfg;
    if (!load_config(o.config, cfg)) return kExitFailure;
    ro.dataset = o.positional[0];
    ro.trajectory = o.trajectory;
    ro.realtime = o.realtime;
    ro.vision_only = o.vision_only;
    if (o.plot) ro.plot = o.plot;
    ro.map = map_options(o);
    ReplaySummary sum;
    if (run_replay(ro, cfg, sum) != 0) return kExitFailure;
    print_replay_summary(sum, stdout);
    std::printf("trajectory    %s\n", o.trajectory);
    if (o.map_trajectory) std::printf("map poses     %s\n", o.map_trajectory);
    if (o.map_out) std::printf("floor map     %s\n", o.map_out);
    if (o.plot) std::printf("plot          %s\n", o.plot);
    return kExitOk;
}

// `suelo map`: the replay with the floor map, saved.
int cmd_map(int argc, char** argv, const Command& c) {
    CommonOptions o;
    const int r = parse_options(argc, argv, c, "cotvMJfu", o);
    if (r >= 0) return r;
    if (o.positional.size() != 1) return usage_error(c, "%s", "expects one DATASET directory");
    if (!o.out) return usage_error(c, "%s", "--out FLOOR.map is required");
    if (const int d = check_outputs(c, {{"--out", o.out},
                                        {"--trajectory", o.trajectory},
                                        {"--map-trajectory", o.map_trajectory}});
        d != 0)
        return d;
    ReplayOptions ro;
    ro.command = "suelo map";
    if (const int w = replay_window(o, c, ro); w != 0) return w;
    Config cfg;
    if (!load_config(o.config, cfg)) return kExitFailure;
    ro.dataset = o.positional[0];
    if (o.trajectory) ro.trajectory = o.trajectory;
    ro.vision_only = o.vision_only;
    ro.map = map_options(o);
    ro.map.out = o.out;
    ReplaySummary sum;
    if (run_replay(ro, cfg, sum) != 0) return kExitFailure;
    print_replay_summary(sum, stdout);
    if (o.trajectory) std::printf("trajectory    %s\n", o.trajectory);
    if (o.map_trajectory) std::printf("map poses     %s\n", o.map_trajectory);
    std::printf("floor map     %s\n", o.out);
    return kExitOk;
}

int cmd_sim(int argc, char** argv, const Command& c) {
    CommonOptions o;
    const int r = parse_options(argc, argv, c, "cRrtTPWSDLMOJ", o);
    if (r >= 0) return r;
    if (!o.positional.empty()) return usage_error(c, "unexpected argument '%s'", o.positional[0]);
    if (const int d = check_outputs(c, {{"--trajectory", o.trajectory},
                                        {"--truth", o.truth},
                                        {"--plot", o.plot},
                                        {"--map-out", o.map_out},
                                        {"--map-trajectory", o.map_trajectory}});
        d != 0)
        return d;
    if (const int d = check_output_dir(c, "--record", o.record); d != 0) return d;
    SimOptions so;
    long long laps = 1;
    if (o.laps && !parse_whole(o.laps, 1, 1000, laps))
        return usage_error(c, "--laps '%s' is not a whole number from 1 to 1000", o.laps);
    so.laps = static_cast<int>(laps);
    so.map = map_options(o);
    if (o.route) so.route = o.route;
    so.realtime = o.realtime;
    if (o.trajectory) so.trajectory = o.trajectory;
    if (o.truth) so.truth = o.truth;
    if (o.plot) so.plot = o.plot;
    if (o.record) so.record = o.record;
    so.stream_stdout = o.to_stdout;
    if (o.duration && !parse_seconds(o.duration, so.duration_s))
        return usage_error(c, "--duration '%s' is not a positive number of seconds", o.duration);
    Config cfg;
    if (!load_config(o.config, cfg)) return kExitFailure;
    SimSummary sum;
    const int rc = run_sim(so, cfg, sum);
    if (sum.frames > 0 || rc == 0) print_sim_summary(sum, stdout);
    if (!so.trajectory.empty()) std::printf("trajectory    %s\n", so.trajectory.c_str());
    if (!so.truth.empty()) std::printf("truth         %s\n", so.truth.c_str());
    if (!so.map.trajectory.empty()) std::printf("map poses     %s\n", so.map.trajectory.c_str());
    if (!so.map.out.empty() && rc == 0) std::printf("floor map     %s\n", so.map.out.c_str());
    if (!so.plot.empty()) std::printf("plot          %s\n", so.plot.c_str());
    return rc == 0 ? kExitOk : kExitFailure;
}

int cmd_error_surface(int argc, char** argv, const Command& c) {
    CommonOptions o;
    const int r = parse_options(argc, argv, c, "cFXoA", o);
    if (r >= 0) return r;
    if (o.positional.size() != 1) return usage_error(c, "%s", "expects one DATASET directory");
    if (!o.frame) return usage_error(c, "%s", "--frame K is required");
    ErrorSurfaceOptions eo;
    eo.dataset = o.positional[0];
    long long frame = 0;
    if (!parse_whole(o.frame, 0, INT_MAX, frame))
        return usage_error(c, "--frame '%s' is not a frame number (0 or more)", o.frame);
    eo.frame = static_cast<int>(frame);
    if (o.patch) {
        if (!parse_int_pair(o.patch, eo.patch_x, eo.patch_y))
            return usage_error(c, "--patch '%s' is not X,Y (whole numbers)", o.patch);
        eo.have_patch = true;
    }
    if (const int d = check_outputs(c, {{"--out", o.out}}); d != 0) return d;
    if (o.out) eo.out = o.out;
    eo.paths = o.paths;
    Config cfg;
    if (!load_config(o.config, cfg)) return kExitFailure;
    return run_error_surface(eo, cfg) == 0 ? kExitOk : kExitFailure;
}

int cmd_optimizers(int argc, char** argv, const Command& c) {
    CommonOptions o;
    const int r = parse_options(argc, argv, c, "coNQs", o);
    if (r >= 0) return r;
    if (o.positional.size() != 1) return usage_error(c, "%s", "expects one DATASET directory");
    if (const int d = check_output_dir(c, "--out", o.out); d != 0) return d;
    OptimizersOptions oo;
    oo.dataset = o.positional[0];
    if (o.out) oo.out = o.out;
    long long v = 0;
    if (o.frames) {
        if (!parse_whole(o.frames, 1, 100000, v))
            return usage_error(c, "--frames '%s' is not a number from 1 to 100000", o.frames);
        oo.frames = static_cast<int>(v);
    }
    if (o.patches) {
        if (!parse_whole(o.patches, 1, 128, v))
            return usage_error(c, "--patches '%s' is not a number from 1 to 128", o.patches);
        oo.patches = static_cast<int>(v);
    }
    if (o.seed) {
        if (!parse_whole(o.seed, 0, 4294967295LL, v))
            return usage_error(c, "--seed '%s' is not a number from 0 to 2^32-1", o.seed);
        oo.seed = static_cast<uint32_t>(v);
    }
    Config cfg;
    if (!load_config(o.config, cfg)) return kExitFailure;
    return run_optimizers(oo, cfg) == 0 ? kExitOk : kExitFailure;
}

// --set, -j and --out into `so`; "" or what is wrong.
std::string take_sweep_option(int ch, const char* arg, SweepOptions& so, const char*& config) {
    switch (ch) {
        case 's': {
            SweepAxis axis;
            const std::string why = parse_sweep_axis(arg, axis);
            if (!why.empty()) return why;
            so.axes.push_back(axis);
            return check_sweep_axes(so.axes);
        }
        case 'j': {
            long long n = 0;
            if (!parse_whole(arg, 1, 256, n))
                return std::string("-j '") + arg + "' is not a number of processes (1-256)";
            so.jobs = static_cast<int>(n);
            return "";
        }
        case 'o':
            so.out = arg;
            return *arg ? "" : "--out: an empty path";
        case 'c':
            config = arg;
            return "";
    }
    return "";
}

int cmd_sweep(int argc, char** argv, const Command& c) {
    static const option kLong[] = {
        {"help", no_argument, nullptr, 'h'},         {"set", required_argument, nullptr, 's'},
        {"jobs", required_argument, nullptr, 'j'},   {"out", required_argument, nullptr, 'o'},
        {"config", required_argument, nullptr, 'c'}, {nullptr, 0, nullptr, 0},
    };
    SweepOptions so;
    const char* config = nullptr;
    const int r = scan_options(argc, argv, c, kLong, ":hj:", nullptr,
                               [&](int ch, const char* arg) -> std::string {
                                   return take_sweep_option(ch, arg, so, config);
                               });
    if (r >= 0) return r;
    if (optind >= argc) return usage_error(c, "%s", "expects one or more DATASET directories");
    so.datasets.assign(argv + optind, argv + argc);
    if (const int d = check_output_dir(c, "--out", so.out.empty() ? nullptr : so.out.c_str());
        d != 0)
        return d;
    Config cfg;
    if (!load_config(config, cfg)) return kExitFailure;
    SweepReport rep;
    const int rc = run_sweep(so, cfg, rep);
    if (!rep.ran) return kExitFailure;
    print_sweep_report(rep, stdout);
    const bool files_ok = so.out.empty() || write_sweep_files(rep, so.out);
    return rc == 0 && files_ok ? kExitOk : kExitFailure;
}

// Its own options: --mm-per-px and --step are no other command's.
int cmd_mosaic(int argc, char** argv, const Command& c) {
    static const option kLong[] = {
        {"help", no_argument, nullptr, 'h'},
        {"config", required_argument, nullptr, 'c'},
        {"out", required_argument, nullptr, 'o'},
        {"trajectory", required_argument, nullptr, 't'},
        {"mm-per-px", required_argument, nullptr, 'm'},
        {"step", required_argument, nullptr, 's'},
        {nullptr, 0, nullptr, 0},
    };
    MosaicOptions mo;
    const char* config = nullptr;
    const int r = scan_options(
        argc, argv, c, kLong, ":hc:", nullptr, [&](int ch, const char* arg) -> std::string {
            switch (ch) {
                case 'c':
                    config = arg;
                    break;
                case 'o':
                    mo.out = arg;
                    break;
                case 't':
                    mo.trajectory = arg;
                    break;
                case 'm':
                    if (!parse_real(arg, 0.001, 1000, mo.mm_per_px))
                        return std::string("--mm-per-px '") + arg + "' is not a number 0.001..1000";
                    break;
                case 's': {
                    long long step = 0;
                    if (!parse_whole(arg, 1, 100000, step))
                        return std::string("--step '") + arg + "' is not a whole number 1..100000";
                    mo.step = static_cast<int>(step);
                    break;
                }
            }
            return "";
        });
    if (r >= 0) return r;
    if (argc - optind != 1) return usage_error(c, "%s", "expects one DATASET directory");
    if (mo.out.empty()) return usage_error(c, "%s", "--out FILE.png is required");
    if (const int d = check_outputs(c, {{"--out", mo.out.c_str()}}); d != 0) return d;
    mo.dataset = argv[optind];
    Config cfg;
    if (!load_config(config, cfg)) return kExitFailure;
    MosaicSummary sum;
    if (run_mosaic(mo, cfg, sum) != 0) return kExitFailure;
    print_mosaic_summary(sum, stdout);
    std::printf("mosaic        %s\n", mo.out.c_str());
    return kExitOk;
}

// Offline from a recording; on the robot the same solver will run on a live
// turn (issue 5 wires `suelo run`).
int cmd_calibrate_mag(int argc, char** argv, const Command& c) {
    CommonOptions o;
    const int r = parse_options(argc, argv, c, "cY", o);
    if (r >= 0) return r;
    if (o.positional.size() != 1) return usage_error(c, "%s", "expects one DATASET directory");
    const bool save = o.save;
    if (save && !o.config) return usage_error(c, "%s", "--save needs --config FILE to write to");
    Config cfg;
    if (!load_config(o.config, cfg)) return kExitFailure;
    hal::EurocDataset ds;
    std::string error;
    if (!hal::load_euroc(o.positional[0], ds, error)) {
        std::fprintf(stderr, "suelo calibrate-mag: %s\n", error.c_str());
        return kExitFailure;
    }
    if (ds.mag.empty()) {
        std::fprintf(stderr, "suelo calibrate-mag: %s has no mav0/mag0/data.csv\n",
                     o.positional[0]);
        return kExitFailure;
    }
    fusion::MagCalibration cal;
    for (const auto& m : ds.mag)
        cal.add(m.field);
    double off[3];
    std::string why;
    if (!cal.solve(off, why)) {
        std::fprintf(stderr, "suelo calibrate-mag: %s\n", why.c_str());
        return kExitFailure;
    }
    std::printf(
        "# hard-iron offset from %d magnetometer samples\n[imu]\n"
        "mag_offset_x = %.5f\nmag_offset_y = %.5f\nmag_offset_z = %.5f\n",
        cal.samples(), off[0], off[1], off[2]);
    if (!save) return kExitOk;
    // Saved to the precision printed above (10 microgauss).
    cfg.imu.mag_offset_x = std::round(off[0] * 1e5) / 1e5;
    cfg.imu.mag_offset_y = std::round(off[1] * 1e5) / 1e5;
    cfg.imu.mag_offset_z = std::round(off[2] * 1e5) / 1e5;
    return save_config_file(c, cfg, o.config);
}

int cmd_calibrate(int argc, char** argv, const Command&) {
    return calibrate_main(argc, argv);
}

const Command kCommands[] = {
    {"run",
     "Runs the firmware on the robot with the Linux device backends (camera, IMU, motors, "
     "telemetry, drive commands) until SIGINT/SIGTERM.",
     "[--config FILE] [--trajectory OUT.tum] [--duration SECONDS] [--map FLOOR.map] "
     "[--map-out FLOOR.map]",
     cmd_run},
    {"record",
     "suelo run, also recording the camera (MJPEG as received), IMU and magnetometer in the "
     "EuRoC/ASL layout suelo replay reads.",
     "--out DIR [--config FILE] [--trajectory OUT.tum] [--duration SECONDS]", cmd_record},
    {"motors-off",
     "Drives the motor lines low and the PWM to 0 (the service runs it after the firmware "
     "exits).",
     "[--config FILE]", cmd_motors_off},
    {"keygen", "Creates a MAVLink 2 signing key file (mode 0600) for drive commands.", "KEY_FILE",
     cmd_keygen},
#ifdef SUELO_HAVE_STATION
    {"station",
     "Watch the robot live and drive it from a web page: receives the pose stream, serves the "
     "page on --http, sends the page's drive controls as signed MANUAL_CONTROL; --mosaic "
     "draws a floor mosaic (suelo mosaic) under the trajectory. Only the page's own origin "
     "(http://IP:PORT of --http; localhost too on 127.0.0.1) may open its WebSocket; "
     "--allow-origin adds another (repeatable).",
     "[--listen IP:PORT (0.0.0.0:14550)] [--http IP:PORT (127.0.0.1:8080)] [--key KEY_FILE] "
     "[--robot IP:PORT] [--serial DEV [--baud N]] [--target-system N] [--record-tum OUT.tum] "
     "[--record-status OUT.csv] [--mosaic FLOOR.png] [--allow-origin http://HOST[:PORT]]... "
     "[--duration S]",
     cmd_station},
#endif
    {"replay",
     "Runs the pipeline on a recorded EuRoC/ASL dataset and writes a TUM trajectory; --from and "
     "--until (seconds after the first frame) replay a window of it; --map localizes in a saved "
     "floor map (from its origin, or anywhere on it with map.start = unknown).",
     "DATASET --trajectory OUT.tum [--config FILE] [--realtime] [--vision-only] [--plot OUT.svg] "
     "[--from SECONDS] [--until SECONDS] [--map FLOOR.map] [--map-out FLOOR.map] "
     "[--map-trajectory MAP.tum]",
     cmd_replay},
    {"map",
     "Builds the floor map of a recorded dataset (keyframes, loop closures, an optimized pose "
     "graph) and saves it; --map-trajectory writes the map-corrected poses; --from and --until "
     "(seconds after the first frame) use a window of the recording.",
     "DATASET --out FLOOR.map [--config FILE] [--vision-only] [--trajectory OUT.tum] "
     "[--from SECONDS] [--until SECONDS] [--map-trajectory MAP.tum] [--map START.map]",
     cmd_map},
    {"sim",
     "Runs the unmodified firmware against the simulated robot driving a route (rect, "
     "trapezoid, square, triangle, triangle-30, a waypoint file, or none) and prints the "
     "thesis's metrics against the simulator's truth.",
     "[--route NAME|FILE] [--laps N] [--config FILE] [--realtime] [--trajectory EST.tum] "
     "[--truth TRUE.tum] [--plot OUT.svg] [--record DIR] [--stdout] [--duration SECONDS] "
     "[--map FLOOR.map] [--map-out FLOOR.map] [--map-trajectory MAP.tum]",
     cmd_sim},
    {"error-surface",
     "Draws one patch's photometric error over its search area (SVG), with the aligner's "
     "optimum; --paths draws every aligner's way there.",
     "DATASET --frame K [--patch X,Y] [--out FILE.svg] [--paths] [--config FILE]",
     cmd_error_surface},
    {"optimizers",
     "Compares the patch aligners (vo.aligner) on a dataset's patches shifted by a known "
     "sub-pixel amount: success from 0-15 px off, error, iterations, time, a brightness step.",
     "DATASET [--out DIR] [--frames N (12)] [--patches N (12)] [--seed N (1)] [--config FILE]",
     cmd_optimizers},
    {"sweep",
     "The thesis's parameter study (Tables 6.2-6.6): replays each DATASET with every cell of a "
     "grid of configuration values (--set KEY=V1,V2,...; KEY1:KEY2=A1:A2,... ties keys; default: "
     "vo.patch_size:vo.search_area 24:52, 32:60, 40:60, 64:80 x vo.min_edge_pixels 8, 16, 24) "
     "and tabulates loop error (Eq. 6.1), frames/s (Eq. 6.2) and real-time ratio (Eq. 6.3), "
     "the best marked.",
     "DATASET... [--set KEY=V1,V2,...]... [-j N] [--out DIR] [--config FILE]", cmd_sweep},
    {"mosaic",
     "Stitches a recording's frames by their poses (suelo replay's, or a TUM file's) into one "
     "picture of the floor, exposure and vignetting compensated, the trajectory drawn on it "
     "(red; the dataset's ground truth blue); prints how well the frames overlap.",
     "DATASET --out FILE.png [--trajectory FILE.tum] [--mm-per-px MM] [--step N] "
     "[--config FILE]",
     cmd_mosaic},
    {"calibrate",
     "The camera's mounting yaw and offset from the rotation axis, the IMU's time offset and "
     "the gyro's scale from a recording of straight legs and turns in place; --distance gives "
     "the scale; replays it before and after; --save writes the configuration.",
     "DATASET [--distance METRES] [--save FILE] [--config FILE]", cmd_calibrate},
    {"calibrate-mag", "Computes the magnetometer's hard-iron offset from a recorded turn.",
     "DATASET [--config FILE [--save]]", cmd_calibrate_mag},
    {"config",
     "Checks a configuration file; --print shows the effective configuration; --save writes it "
     "back to FILE whole (every key, documented).",
     "[--config FILE] [--print] [--save]", cmd_config},
};

void print_main_usage(FILE* out) {
    std::fprintf(out, "usage: suelo <command> [options]\n\ncommands:\n");
    for (const auto& c : kCommands)
        std::fprintf(out, "  %-14s %s\n", c.name, c.summary);
    std::fprintf(out, "\n'suelo <command> --help' describes a command's options.\n");
}

}  // namespace

int cli_main(int argc, char** argv) {
    if (argc < 2) {
        print_main_usage(stderr);
        return kExitUsage;
    }
    const char* name = argv[1];
    if (std::strcmp(name, "--help") == 0 || std::strcmp(name, "-h") == 0 ||
        std::strcmp(name, "help") == 0) {
        print_main_usage(stdout);
        return kExitOk;
    }
    if (std::strcmp(name, "--version") == 0) {
        std::printf("suelo 0.1 (%s build)\n", SUELO_VARIANT);
        return kExitOk;
    }
    for (const auto& c : kCommands) {
        if (std::strcmp(name, c.name) == 0) return c.handler(argc - 1, argv + 1, c);
    }
    std::fprintf(stderr, "suelo: unknown command '%s'\n", name);
    print_main_usage(stderr);
    return kExitUsage;
}

}  // namespace suelo
