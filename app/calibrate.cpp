#include "app/calibrate.h"

#include <getopt.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "app/board_calibration.h"
#include "app/dataset_frames.h"
#include "app/replay_runner.h"
#include "base/durable_file.h"
#include "dataset/euroc_dataset.h"
#include "dataset/tum_file.h"
#include "firmware/config/config.h"
#include "fusion/mount_calibration.h"
#include "vo/flat_field.h"
#include "vo/image.h"

namespace suelo {
namespace {

constexpr const char* kCmd = "suelo calibrate";
constexpr const char* kUsage =
    "usage: suelo calibrate DATASET [--distance METRES] [--save FILE] [--config FILE]\n"
    "       suelo calibrate DATASET --squares NxM --square-mm S [--save FILE] [--config FILE]\n"
    "       suelo calibrate --board-svg FILE [--squares NxM] [--square-mm S]\n"
    "  From a recording (suelo record) of: 3 s at rest, straight legs, turns in place\n"
    "  (README, Calibration): the camera's mounting yaw, its offset from the rotation\n"
    "  axis, the IMU's time offset to the camera and the gyro's scale, each with its\n"
    "  standard error; --distance: the metres driven straight (summed over the legs\n"
    "  between turns; one straight drive between two marks: their distance) gives the\n"
    "  scale (camera.height_above_floor_m). The recording is replayed before and after;\n"
    "  --save writes the configuration (--config's, or the defaults, with the result).\n"
    "  --squares/--square-mm: the camera from a printed checkerboard (NxM squares of S mm,\n"
    "  default 8x6 of 4 mm) on the floor, the robot driven over it and turned on it: the\n"
    "  principal point, the distortion, the height (m/px at the nominal focal length) and\n"
    "  the tilt (camera.mount_pitch_deg, mount_roll_deg). --board-svg writes the board.\n";

struct CalibrateOptions {
    std::string dataset, config, save, board_svg;
    double distance_m = 0;
    bool board = false;  // --squares or --square-mm given
    BoardSpec squares;
};

// --squares / --square-mm; false (usage) when malformed.
bool board_option(int ch, const char* arg, CalibrateOptions& o) {
    o.board = true;
    if (ch == 'q') {
        if (parse_squares(arg, o.squares)) return true;
        std::fprintf(stderr, "%s: --squares '%s' is not NxM squares (3..40 each)\n", kCmd, arg);
        return false;
    }
    char* end = nullptr;
    o.squares.square_mm = std::strtod(arg, &end);
    if (*arg != '\0' && *end == '\0' && o.squares.square_mm >= 1 && o.squares.square_mm <= 100)
        return true;
    std::fprintf(stderr, "%s: --square-mm '%s' is not millimetres 1..100\n", kCmd, arg);
    return false;
}

// 0 to go on, else the exit code.
int parse(int argc, char** argv, CalibrateOptions& o) {
    static const option kLong[] = {{"help", no_argument, nullptr, 'h'},
                                   {"config", required_argument, nullptr, 'c'},
                                   {"save", required_argument, nullptr, 's'},
                                   {"distance", required_argument, nullptr, 'd'},
                                   {"squares", required_argument, nullptr, 'q'},
                                   {"square-mm", required_argument, nullptr, 'm'},
                                   {"board-svg", required_argument, nullptr, 'b'},
                                   {nullptr, 0, nullptr, 0}};
    optind = 1;
    opterr = 0;
    for (int ch; (ch = getopt_long(argc, argv, ":hc:s:d:q:m:b:", kLong, nullptr)) != -1;) {
        char* end = nullptr;
        if (ch == 'h') {
            std::fputs(kUsage, stdout);
            return 3;
        } else if (ch == 'c') {
            o.config = optarg;
        } else if (ch == 'q' || ch == 'm') {
            if (!board_option(ch, optarg, o)) return 2;
        } else if (ch == 'b') {
            o.board_svg = optarg;
        } else if (ch == 's') {
            o.save = optarg;
        } else if (ch == 'd') {
            o.distance_m = std::strtod(optarg, &end);
            if (*optarg == '\0' || *end != '\0' || !(o.distance_m >= 0.05) || o.distance_m > 100) {
                std::fprintf(stderr, "%s: --distance '%s' is not metres 0.05..100\n", kCmd, optarg);
                return 2;
            }
        } else {
            std::fprintf(stderr, "%s: bad option '%s'\n%s", kCmd, argv[optind - 1], kUsage);
            return 2;
        }
    }
    if (!o.board_svg.empty() && argc == optind) return 0;
    if (argc - optind != 1 || !o.board_svg.empty()) {
        std::fprintf(stderr, "%s: expects one DATASET directory (--board-svg: none)\n%s", kCmd,
                     kUsage);
        return 2;
    }
    o.dataset = argv[optind];
    return 0;
}

bool load_cfg(const std::string& path, Config& cfg) {
    std::vector<ConfigError> errors;
    if ((path.empty() || load_config_file(path, cfg, errors)) && validate_config(cfg, errors))
        return true;
    for (const auto& e : errors)
        std::fprintf(stderr, "%s: %s\n", kCmd, e.str().c_str());
    return false;
}

struct Score {
    bool ok = false;
    double loop_pct = 0, gap_mm = 0, ate_mm = NAN;
};

// The ground truth at t (linear), seen from its pose at t0: the frame a
// replay's trajectory is in.
struct TruthFrame {
    const std::vector<hal::GroundTruthPose>& gt;
    bool at(hal::TimeNs t, double& x, double& y) const;
};

bool TruthFrame::at(hal::TimeNs t, double& x, double& y) const {
    if (gt.size() < 2 || t < gt.front().t || t > gt.back().t) return false;
    size_t k = 1;
    while (k + 1 < gt.size() && gt[k].t < t)
        ++k;
    const double f =
        static_cast<double>(t - gt[k - 1].t) / static_cast<double>(gt[k].t - gt[k - 1].t);
    x = gt[k - 1].x + f * (gt[k].x - gt[k - 1].x);
    y = gt[k - 1].y + f * (gt[k].y - gt[k - 1].y);
    return true;
}

// RMS position error against the ground truth (NaN without one).
double ate_mm(const std::vector<hal::TumPose>& est, const std::vector<hal::GroundTruthPose>& gt) {
    const TruthFrame truth{gt};
    double x0, y0;
    if (est.empty() || !truth.at(est.front().t, x0, y0)) return NAN;
    size_t k = 0;
    while (k + 1 < gt.size() && gt[k + 1].t <= est.front().t)
        ++k;
    const double c = std::cos(gt[k].yaw), s = std::sin(gt[k].yaw);
    double sum = 0;
    int n = 0;
    for (const auto& p : est) {
        double x, y;
        if (!truth.at(p.t, x, y)) continue;
        const double rx = c * (x - x0) + s * (y - y0), ry = -s * (x - x0) + c * (y - y0);
        sum += (p.x - rx) * (p.x - rx) + (p.y - ry) * (p.y - ry);
        ++n;
    }
    return n ? 1e3 * std::sqrt(sum / n) : NAN;
}

// One replay of the recording into `tum`, its poses read back.
bool replay(const std::string& dataset, const Config& cfg, const CameraGeometry* camera,
            bool vision_only, const std::string& tum, std::vector<hal::TumPose>& poses,
            Score& score) {
    ReplayOptions ro;
    ro.command = kCmd;
    ro.dataset = dataset;
    ro.trajectory = tum;
    ro.vision_only = vision_only;
    ro.quiet = true;
    ro.list_problems = false;
    ro.camera = camera;
    ReplaySummary sum;
    if (run_replay(ro, cfg, sum) != 0) return false;
    std::string error;
    if (!hal::read_tum(tum, poses, error)) {
        std::fprintf(stderr, "%s: %s\n", kCmd, error.c_str());
        return false;
    }
    score.ok = true;
    score.loop_pct = sum.loop_error_pct;
    score.gap_mm = sum.end_gap_mm;
    return true;
}

// The vision-only trajectory and the gyro, in seconds from the first frame.
void calibration_input(const std::vector<hal::TumPose>& poses, const hal::EurocDataset& ds,
                       std::vector<fusion::TrackPoint>& track,
                       std::vector<fusion::GyroPoint>& gyro) {
    const hal::TimeNs t0 = ds.frames.front().t;
    for (const auto& p : poses)
        track.push_back({1e-9 * static_cast<double>(p.t - t0), p.x, p.y, p.yaw});
    for (const auto& s : ds.imu)
        gyro.push_back({1e-9 * static_cast<double>(s.t - t0), s.gyro[2]});
}

double mount_yaw_deg_of(const CameraGeometry& g) {  // R_bc = Rz(a) x the default mounting
    return std::atan2(g.R_bc[0], -g.R_bc[1]) * 180.0 / M_PI;
}

struct Result {
    fusion::MountCalibration mount;
    double scale = 1.0;  // the true metres per metre of the model's
    bool scaled = false;
    CameraGeometry camera;  // the calibrated camera
    double yaw_deg = 0, offset_x_m = 0, offset_y_m = 0;
};

// The recording's camera with the calibration applied.
void apply(const CameraGeometry& yaml, Result& r) {
    r.camera = yaml;
    r.camera.height_m = yaml.height_m * r.scale;
    r.yaw_deg = mount_yaw_deg_of(yaml) + r.mount.yaw_deg.value;
    const double a = r.mount.yaw_deg.value * M_PI / 180.0, c = std::cos(a), s = std::sin(a);
    for (int k = 0; k < 3; ++k) {  // Rz(a) R_yaml
        const double x = yaml.R_bc[k], y = yaml.R_bc[3 + k];
        r.camera.R_bc[k] = c * x - s * y;
        r.camera.R_bc[3 + k] = s * x + c * y;
    }
    r.offset_x_m = yaml.t_bc[0] + r.scale * r.mount.offset_x_m.value;
    r.offset_y_m = yaml.t_bc[1] + r.scale * r.mount.offset_y_m.value;
    r.camera.t_bc[0] = r.offset_x_m;
    r.camera.t_bc[1] = r.offset_y_m;
}

void print_result(const Result& r, const CameraGeometry& yaml) {
    const fusion::MountCalibration& m = r.mount;
    std::printf(
        "recording      %.1f s, %.3f m straight (the yaw's %.3f m in %d legs), %.0f deg in "
        "%d turns in place (fit %.2f mm RMS)\n",
        m.duration_s, m.straight_m, m.straight_driven_m, m.yaw_legs, m.turned_deg, m.turns,
        1e3 * m.turn_residual_m);
    std::printf("%-26s %12s %10s\n", "estimate", "value", "+- (1 sd)");
    std::printf("%-26s %12.3f %10.3f\n", "camera.mount_yaw_deg", r.yaw_deg, m.yaw_deg.sd);
    std::printf("%-26s %12.2f %10.2f\n", "camera.offset_x_m (mm)", 1e3 * r.offset_x_m,
                1e3 * r.scale * m.offset_x_m.sd);
    std::printf("%-26s %12.2f %10.2f\n", "camera.offset_y_m (mm)", 1e3 * r.offset_y_m,
                1e3 * r.scale * m.offset_y_m.sd);
    std::printf("%-26s %12.2f %10.2f\n", "imu.time_offset_ms", m.time_offset_ms.value,
                m.time_offset_ms.sd);
    std::printf("%-26s %12.4f %10.4f  (not saved: fusion learns it; for the record)\n",
                "gyro scale error", m.gyro_scale.value, m.gyro_scale.sd);
    if (r.scaled)
        std::printf("%-26s %12.5f %10s  (m/px %.4e, was %.4e: x %.4f)\n",
                    "camera.height_above_floor_m", r.camera.height_m, "marks",
                    r.camera.metres_per_pixel(), yaml.metres_per_pixel(), r.scale);
    else
        std::printf("%-26s %12.5f %10s  (unchanged: --distance METRES gives it)\n",
                    "camera.height_above_floor_m", r.camera.height_m, "-");
}

void print_score(const char* name, const Score& s) {
    if (!s.ok) {
        std::printf("%-8s replay failed\n", name);
        return;
    }
    std::printf("%-8s loop error %.3f %%, end gap %.2f mm", name, s.loop_pct, s.gap_mm);
    if (std::isfinite(s.ate_mm)) std::printf(", ATE %.2f mm", s.ate_mm);
    std::printf("\n");
}

// The result into the configuration: the recording's camera (intrinsics,
// the scale) and the mounting and timing found.
void to_config(const Result& r, const hal::EurocDataset& ds, Config& cfg) {
    // Divided by a whole power of ten: the nearest double, which prints short.
    auto round_to = [](double v, double per) { return std::round(v * per) / per; };
    Config::Camera& c = cfg.camera;
    c.width = ds.width;
    c.height = ds.height;
    c.fx = r.camera.fx;
    c.fy = r.camera.fy;
    c.cx = r.camera.cx;
    c.cy = r.camera.cy;
    c.k1 = r.camera.k1;
    c.k2 = r.camera.k2;
    c.p1 = r.camera.p1;
    c.p2 = r.camera.p2;
    c.height_above_floor_m = round_to(r.camera.height_m, 1e6);
    c.mount_yaw_deg = round_to(r.yaw_deg, 1e3);
    c.offset_x_m = round_to(r.offset_x_m, 1e5);
    c.offset_y_m = round_to(r.offset_y_m, 1e5);
    cfg.imu.time_offset_ms = round_to(r.mount.time_offset_ms.value, 100);
}

bool save(const std::string& path, const Config& cfg) {
    DurableFile f;
    std::string error;
    if (f.open(path, error)) print_config(cfg, f.stream());
    if (!f.stream() || !f.commit(error)) {
        std::fprintf(stderr, "%s: %s\n", kCmd, error.c_str());
        return false;
    }
    std::printf("saved to %s\n", path.c_str());
    return true;
}

// The scratch trajectory files, removed with their directory.
struct Scratch {
    char dir[64] = "";
    std::string file(const char* name) const { return std::string(dir) + "/" + name; }
    bool make() {
        const char* tmp = std::getenv("TMPDIR");
        std::snprintf(dir, sizeof dir, "%s/suelo-calibrate-XXXXXX",
                      tmp && *tmp && std::strlen(tmp) < 30 ? tmp : "/tmp");
        return mkdtemp(dir) != nullptr;
    }
    ~Scratch() {
        if (!*dir) return;
        for (const char* n : {"vision.tum", "before.tum", "after.tum"})
            unlink(file(n).c_str());
        rmdir(dir);
    }
};

bool solve(const CalibrateOptions& o, const hal::EurocDataset& ds,
           const std::vector<hal::TumPose>& vision, Result& r) {
    std::vector<fusion::TrackPoint> track;
    std::vector<fusion::GyroPoint> gyro;
    calibration_input(vision, ds, track, gyro);
    std::string why;
    if (!fusion::calibrate_mount(track, gyro, fusion::MountCalibrationParams{}, r.mount, why)) {
        std::fprintf(stderr, "%s: %s: %s\n", kCmd, o.dataset.c_str(), why.c_str());
        return false;
    }
    if (o.distance_m > 0) {
        if (r.mount.straight_m < 0.05) {
            std::fprintf(stderr,
                         "%s: %s: --distance: only %.3f m of straight legs seen; drive straight "
                         "between the two marks, at rest at each\n",
                         kCmd, o.dataset.c_str(), r.mount.straight_m);
            return false;
        }
        r.scale = o.distance_m / r.mount.straight_m;
        r.scaled = true;
    }
    apply(ds.camera, r);
    return true;
}

int run(const CalibrateOptions& o, const Config& cfg, const hal::EurocDataset& ds) {
    Scratch tmp;
    if (!tmp.make()) {
        std::fprintf(stderr, "%s: cannot make a scratch directory: %s\n", kCmd,
                     std::strerror(errno));
        return 1;
    }
    std::vector<hal::TumPose> poses;
    Score before, after;
    if (!replay(o.dataset, cfg, nullptr, true, tmp.file("vision.tum"), poses, before)) return 1;
    Result r;
    if (!solve(o, ds, poses, r)) return 1;
    print_result(r, ds.camera);
    if (replay(o.dataset, cfg, nullptr, false, tmp.file("before.tum"), poses, before))
        before.ate_mm = ate_mm(poses, ds.groundtruth);
    Config cal = cfg;
    to_config(r, ds, cal);
    if (replay(o.dataset, cal, &r.camera, false, tmp.file("after.tum"), poses, after))
        after.ate_mm = ate_mm(poses, ds.groundtruth);
    print_score("before", before);
    print_score("after", after);
    return o.save.empty() || save(o.save, cal) ? 0 : 1;
}

#ifdef SUELO_HAVE_OPENCV
// Up to 240 of the recording's frames, evenly spread, decoded to grey.
bool board_frames(const hal::EurocDataset& ds, std::vector<vo::Image>& images) {
    drivers::MjpegDecoder dec(ds.width, ds.height);
    const vo::FlatField flat(ds.camera, ds.width, ds.height, 0.0);
    const size_t step = std::max<size_t>(1, ds.frames.size() / 240);
    for (size_t k = 0; k < ds.frames.size(); k += step) {
        images.emplace_back(ds.width, ds.height);
        if (!load_dataset_frame(ds, k, dec, flat, images.back(), "calibrate")) return false;
    }
    return true;
}

void print_board(const BoardCalibration& b, const CameraGeometry& yaml) {
    std::printf("board          found in %d of %d frames searched, reprojection %.3f px RMS\n",
                b.views, b.frames, b.rms_px);
    std::printf("%-30s %12s %10s %12s\n", "estimate", "value", "+- (1 sd)", "was");
    std::printf("%-30s %12.6f %10.6f %12.6f\n", "camera.height_above_floor_m", b.height_m,
                b.height_sd, yaml.height_m);
    std::printf("%-30s %12.4e %10.1e %12.4e  (at the nominal mean focal length %.1f px)\n",
                "metres per pixel", b.camera.metres_per_pixel(),
                b.height_sd * 2 / (yaml.fx + yaml.fy), yaml.metres_per_pixel(),
                0.5 * (yaml.fx + yaml.fy));
    std::printf("%-30s %12.2f %10s %12.2f\n", "camera.fx", b.camera.fx, "-", yaml.fx);
    std::printf("%-30s %12.2f %10s %12.2f\n", "camera.fy", b.camera.fy, "-", yaml.fy);
    std::printf("%-30s %12.2f %10s %12.2f\n", "camera.cx", b.camera.cx, "-", yaml.cx);
    std::printf("%-30s %12.2f %10s %12.2f\n", "camera.cy", b.camera.cy, "-", yaml.cy);
    std::printf("%-30s %12.4f %10s %12.4f\n", "camera.k1", b.camera.k1, "-", yaml.k1);
    std::printf("%-30s %12.4f %10s %12.4f\n", "camera.k2", b.camera.k2, "-", yaml.k2);
    std::printf("%-30s %12.3f %10.3f\n", "camera.mount_pitch_deg", b.pitch_deg, b.pitch_sd);
    std::printf("%-30s %12.3f %10.3f\n", "camera.mount_roll_deg", b.roll_deg, b.roll_sd);
    std::printf(
        "(the mounting yaw and offset: suelo calibrate DATASET on a textured-floor drive)\n");
}

void board_to_config(const BoardCalibration& b, const hal::EurocDataset& ds, Config& cfg) {
    auto round_to = [](double v, double per) { return std::round(v * per) / per; };
    Config::Camera& c = cfg.camera;
    c.width = ds.width;
    c.height = ds.height;
    c.fx = round_to(b.camera.fx, 1e3);
    c.fy = round_to(b.camera.fy, 1e3);
    c.cx = round_to(b.camera.cx, 1e3);
    c.cy = round_to(b.camera.cy, 1e3);
    c.k1 = round_to(b.camera.k1, 1e5);
    c.k2 = round_to(b.camera.k2, 1e5);
    c.p1 = c.p2 = 0;
    c.height_above_floor_m = round_to(b.height_m, 1e6);
    c.mount_pitch_deg = round_to(b.pitch_deg, 1e3);
    c.mount_roll_deg = round_to(b.roll_deg, 1e3);
}

int run_board(const CalibrateOptions& o, const Config& cfg, const hal::EurocDataset& ds) {
    std::vector<vo::Image> images;
    if (!board_frames(ds, images)) return 1;
    std::vector<GreyFrame> frames;
    for (const auto& im : images)
        frames.push_back({im.view().data});
    BoardCalibration b;
    std::string why;
    if (!calibrate_board(frames, ds.width, ds.height, o.squares, ds.camera, b, why)) {
        std::fprintf(stderr, "%s: %s: %s\n", kCmd, o.dataset.c_str(), why.c_str());
        return 1;
    }
    print_board(b, ds.camera);
    Config cal = cfg;
    board_to_config(b, ds, cal);
    return o.save.empty() || save(o.save, cal) ? 0 : 1;
}

int write_board_svg(const CalibrateOptions& o) {
    DurableFile f;
    std::string error;
    if (f.open(o.board_svg, error)) std::fputs(board_svg(o.squares).c_str(), f.stream());
    if (!f.stream() || !f.commit(error)) {
        std::fprintf(stderr, "%s: %s\n", kCmd, error.c_str());
        return 1;
    }
    std::printf("wrote %s: %dx%d squares of %g mm\n", o.board_svg.c_str(), o.squares.cols,
                o.squares.rows, o.squares.square_mm);
    return 0;
}
#else
int run_board(const CalibrateOptions&, const Config&, const hal::EurocDataset&) {
    std::fprintf(stderr, "%s: --squares: this build has no OpenCV (host builds only)\n", kCmd);
    return 1;
}
int write_board_svg(const CalibrateOptions&) {
    std::fprintf(stderr, "%s: --board-svg: this build has no OpenCV (host builds only)\n", kCmd);
    return 1;
}
#endif

}  // namespace

int calibrate_main(int argc, char** argv) {
    CalibrateOptions o;
    if (const int r = parse(argc, argv, o); r != 0) return r == 3 ? 0 : r;
    if (!o.board_svg.empty()) return write_board_svg(o);
    if (o.board && o.distance_m > 0) {
        std::fprintf(stderr, "%s: --distance is for a textured-floor drive, not --squares\n", kCmd);
        return 2;
    }
    Config cfg;
    if (!load_cfg(o.config, cfg)) return 1;
    std::string error;
    if (!o.save.empty() && !check_output_path(o.save, error)) {
        std::fprintf(stderr, "%s: --save %s\n", kCmd, error.c_str());
        return 1;
    }
    hal::EurocDataset ds;
    if (!hal::load_euroc(o.dataset, ds, error)) {
        std::fprintf(stderr, "%s: %s\n", kCmd, error.c_str());
        return 1;
    }
    if (o.board) return run_board(o, cfg, ds);
    if (ds.imu.empty()) {
        std::fprintf(stderr, "%s: %s has no IMU samples: record with the IMU connected\n", kCmd,
                     o.dataset.c_str());
        return 1;
    }
    return run(o, cfg, ds);
}

}  // namespace suelo
