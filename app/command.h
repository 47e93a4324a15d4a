// The commands' shared plumbing (app/cli.cpp's and app/laptop/commands.cpp's):
// the command table's entry, usage errors, output checks, the configuration
// loaded and saved, and the getopt loop with the options most commands share.
#pragma once

#include <getopt.h>

#include <cstring>
#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

#include "app/cli.h"
#include "app/map_runner.h"
#include "firmware/config/config.h"

namespace suelo {

struct Command {
    const char* name;
    const char* summary;
    const char* usage;  // options, one per line
    int (*handler)(int argc, char** argv, const Command& self);
};

// A number of seconds, 0 or more; more than 0.
bool parse_nonnegative(const char* text, double& out);
bool parse_seconds(const char* text, double& out);

// "suelo NAME: " fmt (with arg), the usage and a hint, on stderr: kExitUsage.
int usage_error(const Command& c, const char* fmt, const char* arg);

// A command's output files, checked before its work starts: none an empty
// path, no two the same (one would overwrite the other): usage errors;
// each absent or a regular file, never a directory, FIFO or device
// (base/durable_file.h): a failure. 0, or the exit code, printed.
int check_outputs(const Command& c,
                  std::initializer_list<std::pair<const char*, const char*>> files);

// An output directory (--record, --out DIR), checked the same way: absent
// or a directory. 0, or the exit code, printed.
int check_output_dir(const Command& c, const char* option, const char* path);

void print_help(const Command& c);

// Loads the defaults, then FILE when given; prints every error. Returns true
// when the configuration is usable.
bool load_config(const char* file, Config& cfg);

// The configuration written back whole to `file` (firmware/config's
// writer: every key, documented, durably). The exit code, printed.
int save_config_file(const Command& c, const Config& cfg, const char* file);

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

int parse_options(int argc, char** argv, const Command& c, const char* allowed, CommonOptions& o);

// --map, --map-out and --map-trajectory.
MapOptions map_options(const CommonOptions& o);

}  // namespace suelo
