#include "app/cli.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "app/calibrate.h"
#include "app/command.h"
#include "app/number_arg.h"
#include "app/replay_runner.h"
#include "app/run_robot.h"
#include "base/log.h"
#include "dataset/euroc_dataset.h"
#include "firmware/config/config.h"
#include "fusion/mag_calibration.h"
#include "protocol/signing_key.h"

namespace suelo {
namespace {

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

// The robot's commands: every build has them.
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

// The laptop's commands (app/laptop/commands.cpp): a build without them
// (the robot's, app/main.cpp) names them when asked for one.
const char* const kLaptopCommands[] = {"station",    "sim",   "error-surface",
                                       "optimizers", "sweep", "mosaic"};

void print_main_usage(FILE* out, CommandList extra) {
    std::fprintf(out, "usage: suelo <command> [options]\n\ncommands:\n");
    for (const auto& c : kCommands)
        std::fprintf(out, "  %-14s %s\n", c.name, c.summary);
    for (size_t i = 0; i < extra.size; ++i)
        std::fprintf(out, "  %-14s %s\n", extra.begin[i].name, extra.begin[i].summary);
    if (extra.size == 0)
        std::fprintf(out,
                     "\nThe robot's build: the laptop's commands (sim, sweep, mosaic, ...) "
                     "are in the laptop's (make host: build/host/suelo).\n");
    std::fprintf(out, "\n'suelo <command> --help' describes a command's options.\n");
}

}  // namespace

int cli_main(int argc, char** argv, CommandList extra) {
    if (argc < 2) {
        print_main_usage(stderr, extra);
        return kExitUsage;
    }
    const char* name = argv[1];
    if (std::strcmp(name, "--help") == 0 || std::strcmp(name, "-h") == 0 ||
        std::strcmp(name, "help") == 0) {
        print_main_usage(stdout, extra);
        return kExitOk;
    }
    if (std::strcmp(name, "--version") == 0) {
        std::printf("suelo 0.1 (%s build%s)\n", SUELO_VARIANT,
                    extra.size == 0 ? ", the robot's commands" : "");
        return kExitOk;
    }
    for (const auto& c : kCommands)
        if (std::strcmp(name, c.name) == 0) return c.handler(argc - 1, argv + 1, c);
    for (size_t i = 0; i < extra.size; ++i)
        if (std::strcmp(name, extra.begin[i].name) == 0)
            return extra.begin[i].handler(argc - 1, argv + 1, extra.begin[i]);
    for (const char* laptop : kLaptopCommands)
        if (std::strcmp(name, laptop) == 0) {
            std::fprintf(stderr,
                         "suelo %s: a laptop command, not in this build (the robot's, %s); run it "
                         "with the laptop's suelo (make host: build/host/suelo)\n",
                         name, SUELO_VARIANT);
            return kExitUsage;
        }
    std::fprintf(stderr, "suelo: unknown command '%s'\n", name);
    print_main_usage(stderr, extra);
    return kExitUsage;
}

}  // namespace suelo
