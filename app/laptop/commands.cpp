#include "app/laptop/commands.h"

#include <climits>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "app/command.h"
#include "app/laptop/error_surface.h"
#include "app/laptop/mosaic_runner.h"
#include "app/laptop/optimizers.h"
#include "app/laptop/sim_runner.h"
#include "app/laptop/sweep.h"
#include "app/laptop/sweep_report.h"
#include "app/number_arg.h"
#include "firmware/config/config.h"
#ifdef SUELO_HAVE_STATION
#include "station/station.h"
#endif

namespace suelo {
namespace {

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

const Command kLaptopCommands[] = {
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
};

}  // namespace

CommandList laptop_commands() {
    return {kLaptopCommands, sizeof kLaptopCommands / sizeof kLaptopCommands[0]};
}

}  // namespace suelo
