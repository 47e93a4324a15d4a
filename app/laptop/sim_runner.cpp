#include "app/laptop/sim_runner.h"

#include <signal.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <memory>
#include <vector>

#include "app/robot_devices.h"
#include "app/run_metrics.h"
#include "app/svg_plot.h"
#include "base/durable_file.h"
#include "base/log.h"
#include "base/rotation.h"
#include "dataset/groundtruth_file.h"
#include "dataset/recorder.h"
#include "dataset/replay_devices.h"
#include "drivers/differential_drive.h"
#include "drivers/l298n.h"
#include "firmware/config/camera_config.h"
#include "firmware/robot/pipeline_config.h"
#include "firmware/robot/robot.h"
#include "firmware/robot/route_follower.h"
#include "hal/emu/manual_clock.h"
#include "hal/linux/clock_linux.h"
#include "hal/linux/stop_signals.h"
#include "hal/linux/sys.h"
#include "hal/linux/udp_socket.h"
#include "hal/sim/floor_texture.h"
#include "hal/sim/sim_camera.h"
#include "hal/sim/sim_imu.h"
#include "hal/sim/sim_world.h"

namespace suelo {
namespace {

// Keeps every estimated pose (reserved up front; the sim is not the robot).
class Collect final : public PoseSink {
  public:
    Collect() { poses.reserve(1 << 16); }
    // A frame's pose each: the gyro-only poses of an outage go to the
    // stream alone (fusion::kPoseGyroOnly).
    void write(const fusion::PoseSample& p) override {
        if (!(p.flags & fusion::kPoseGyroOnly)) poses.push_back(p);
    }
    std::vector<fusion::PoseSample> poses;
};

// Standard output as a byte stream (text telemetry with --stdout). A reader
// that went away (--stdout | head -1: EPIPE, SIGPIPE being ignored) ends
// the output quietly; the run goes on.
class StdoutStream final : public hal::ByteStream {
  public:
    ssize_t read(uint8_t*, size_t) override { return 0; }
    ssize_t write(const uint8_t* buf, size_t len) override {
        if (closed_) return -EPIPE;
        const ssize_t n = ::write(1, buf, len);
        if (n < 0 && errno == EPIPE) closed_ = true;
        return n < 0 ? -errno : n;
    }

  private:
    bool closed_ = false;
};

bool write_tum(const std::string& path, const char* what,
               const std::vector<fusion::PoseSample>& poses) {
    DurableFile f;
    std::string error;
    if (f.open(path, error)) {
        std::fprintf(f.stream(), "# suelo sim: %s\n# t x y z qx qy qz qw\n", what);
        for (const auto& p : poses)
            write_tum_line(f.stream(), p);
        if (f.commit(error)) return true;
    }
    std::fprintf(stderr, "suelo sim: %s\n", error.c_str());
    return false;
}

fusion::PoseSample truth_pose(const sim::FrameTruth& t) {
    fusion::PoseSample p;
    p.t = t.t;
    p.x = t.x;
    p.y = t.y;
    p.yaw = t.yaw;
    const Quaternion q = quaternion_from_yaw(t.yaw);
    p.qz = q.z;
    p.qw = q.w;
    return p;
}

bool load_sim_route(const SimOptions& opt, Route& route, SimSummary& sum) {
    const bool drive_route = opt.route != "none";
    std::string error;
    if (drive_route && !load_route(opt.route, route, error)) {
        std::fprintf(stderr, "suelo sim: --route %s\n", error.c_str());
        return false;
    }
    if (drive_route && opt.laps > 1) {
        // The circuit over again: each lap ends back at the start.
        const std::vector<Waypoint> lap = route.points;
        for (int k = 1; k < opt.laps; ++k)
            route.points.insert(route.points.end(), lap.begin(), lap.end());
        route.name += " x " + std::to_string(opt.laps) + " laps";
    }
    sum.route = drive_route ? route.name : "none";
    sum.route_m = drive_route ? route.length() : 0.0;
    return true;
}

// Simulated (inline scheduler, as fast as it goes) or real time; the wall
// clock measures the run, the UTC clock dates the drive commands.
struct SimClocks {
    SimClocks(bool realtime, hal::TimeNs t0)
        : sim(t0),
          real(wall, t0),
          clock(realtime ? static_cast<hal::Clock&>(real) : static_cast<hal::Clock&>(sim)) {}
    hal::LinuxClock wall;
    hal::RealtimeClock utc;
    hal::ManualClock sim;
    hal::OffsetClock real;
    hal::Clock& clock;
};

// The floor the camera sees: sim.texture, or the procedural one; laid as
// tiles of sim.tile_mm when set, with joints of sim.grout_mm.
bool load_floor(const Config& cfg, sim::FloorRaster& floor) {
    const uint32_t seed = static_cast<uint32_t>(cfg.sim.seed);
    if (cfg.sim.texture.empty() && cfg.sim.floor == "marble") {
        floor = sim::FloorRaster::procedural(
            sim::MarbleTexture(seed, cfg.sim.marble_vein_mm * 1e-3, cfg.sim.marble_vein_depth),
            cfg.sim.texture_size, cfg.sim.texel_mm * 1e-3);
    } else if (cfg.sim.texture.empty()) {
        const int n = cfg.sim.texture_size;  // a power of two (validate_config)
        floor = sim::FloorRaster::procedural(sim::FloorTexture(seed, cfg.sim.feature_mm * 1e-3), n,
                                             cfg.sim.texel_mm * 1e-3);
    } else {
        std::string error;
        floor = sim::FloorRaster::from_png(cfg.sim.texture, cfg.sim.texel_mm * 1e-3, error);
        if (floor.empty()) {
            std::fprintf(stderr, "suelo sim: sim.texture: %s\n", error.c_str());
            return false;
        }
    }
    if (cfg.sim.tile_mm > 0.0) {
        const int period = static_cast<int>(std::lround(cfg.sim.tile_mm / cfg.sim.texel_mm));
        if (period >= floor.size()) {
            std::fprintf(stderr,
                         "suelo sim: sim.tile_mm: %.1f mm is not smaller than the floor texture "
                         "(%.1f mm), which repeats at its own size\n",
                         cfg.sim.tile_mm, floor.size() * cfg.sim.texel_mm);
            return false;
        }
        floor = floor.tiled(period);
    }
    if (cfg.sim.grout_mm > 0.0)
        floor = floor.with_joints(
            static_cast<int>(std::lround(cfg.sim.grout_mm / cfg.sim.texel_mm)),
            std::max(1, static_cast<int>(std::lround(cfg.sim.grout_width_mm / cfg.sim.texel_mm))),
            cfg.sim.grout_darkness);
    return true;
}

sim::WorldParams world_params(const Config& cfg) {
    sim::WorldParams wp;
    wp.wheel_base_m = cfg.motors.wheel_base_m;
    wp.max_wheel_speed_mps = cfg.motors.max_wheel_speed_mps;
    wp.motor_time_constant_s = cfg.sim.motor_time_constant_s;
    wp.left_scale = cfg.sim.left_wheel_scale;
    wp.right_scale = cfg.sim.right_wheel_scale;
    wp.slip = cfg.sim.wheel_slip;
    wp.seed = static_cast<uint32_t>(cfg.sim.seed) * 7 + 1;
    return wp;
}

sim::CameraParams camera_params(const Config& cfg) {
    sim::CameraParams cp;
    cp.width = cfg.camera.width;
    cp.height = cfg.camera.height;
    cp.fps = cfg.camera.fps;
    cp.geometry = camera_from_config(cfg);
    cp.exposure_s = cfg.sim.exposure_us * 1e-6;
    cp.max_blur_samples = cfg.sim.motion_blur ? 4 : 1;
    cp.noise = cfg.sim.noise;
    cp.exposure_drift = cfg.sim.exposure_drift;
    cp.stall_every_s = cfg.sim.stall_every_s;
    cp.stall_s = cfg.sim.stall_s;
    cp.light_step_every_s = cfg.sim.light_step_every_s;
    cp.light_step_gain = cfg.sim.light_step_gain;
    cp.light_step_offset = cfg.sim.light_step_offset;
    cp.light = cfg.sim.light;
    cp.contrast = cfg.sim.contrast;
    cp.drop_rate = cfg.sim.drop_rate;
    cp.specular = cfg.sim.specular;
    cp.specular_px = cfg.sim.specular_px;
    cp.shadow = cfg.sim.shadow;
    cp.relief_m = cfg.sim.relief_mm * 1e-3;
    cp.relief_wavelength_m = cfg.sim.relief_wavelength_mm * 1e-3;
    cp.mjpeg = cfg.sim.mjpeg;
    cp.jpeg_quality = cfg.sim.jpeg_quality;
    cp.seed = static_cast<uint32_t>(cfg.sim.seed) * 13 + 3;
    return cp;
}

sim::ImuParams imu_params(const Config& cfg) {
    sim::ImuParams ip;
    ip.gyro_address = static_cast<uint8_t>(cfg.imu.gyro_address);
    ip.accel_address = static_cast<uint8_t>(cfg.imu.accel_address);
    ip.mag_address = static_cast<uint8_t>(cfg.imu.mag_address);
    ip.gyro_scale_error = cfg.sim.gyro_scale_error;
    ip.delay_ns = static_cast<hal::TimeNs>(std::llround(cfg.sim.imu_delay_ms * 1e6));
    ip.seed = static_cast<uint32_t>(cfg.sim.seed) * 17 + 5;
    return ip;
}

// The simulated robot: its body, camera and IMU chips (read by the real
// drivers), and the L298N lines the real motor drivers write.
struct SimHardware {
    SimHardware(const Config& cfg, const sim::FloorRaster& floor, hal::Clock& clock, hal::TimeNs t0)
        : cp(camera_params(cfg)),
          world(world_params(cfg), t0),
          camera(cp, world, floor, clock, t0 + 5 * hal::kNsPerMs),
          bus(imu_params(cfg), world, clock),
          imu(bus, clock, cfg),
          in1(world, clock, 0),
          in2(world, clock, 1),
          in3(world, clock, 2),
          in4(world, clock, 3),
          ena(world, clock, 0),
          enb(world, clock, 1),
          left(in1, in2, ena, false),
          right(in3, in4, enb, false) {}
    const sim::CameraParams cp;
    sim::SimWorld world;
    sim::SimCamera camera;
    sim::SimImuBus bus;
    ImuChips imu;
    sim::SimLine in1, in2, in3, in4;
    sim::SimPwm ena, enb;
    drivers::L298nMotor left, right;
    std::unique_ptr<drivers::DifferentialDrive> drive;
};

// What the simulated robot talks through, as on the robot: the telemetry
// socket (UDP), stdout (--stdout), the drive-command key, the recorder
// (--record).
struct SimLinks {
    std::unique_ptr<hal::UdpSocket> udp;
    StdoutStream out;
    mavlink::SigningKey key;
    bool have_key = false;
    std::unique_ptr<Recorder> recorder;
};

// Opens the links in that order; false when one cannot (reported).
bool open_links(const Config& cfg, const SimOptions& opt, SimLinks& links) {
    std::string error;
    if (open_telemetry_socket(cfg, hal::linux_sys(), links.udp, error) < 0) {
        std::fprintf(stderr, "suelo sim: %s\n", error.c_str());
        return false;
    }
    if (load_drive_key(cfg, "suelo sim", links.key, links.have_key) < 0) return false;
    // Simulated time: nothing is late, so the recording drops nothing.
    if (!opt.record.empty() &&
        !(links.recorder = open_recorder(cfg, opt.record, !opt.realtime, "suelo sim: --record")))
        return false;
    return true;
}

RobotDevices sim_devices(SimHardware& hw, SimLinks& links, const SimOptions& opt,
                         RouteFollower* follower, const hal::Clock& utc) {
    Recorder* recorder = links.recorder.get();
    RobotDevices dev;
    dev.camera = recorder ? &recorder->camera(hw.camera) : static_cast<hal::Camera*>(&hw.camera);
    dev.imu =
        recorder ? &recorder->imu(hw.imu.source) : static_cast<hal::ImuSource*>(&hw.imu.source);
    dev.udp = links.udp.get();
    dev.serial = opt.stream_stdout ? &links.out : nullptr;
    dev.drive = hw.drive.get();
    dev.follower = follower;
    dev.key = links.have_key ? &links.key : nullptr;
    dev.utc = &utc;
    dev.chips = &hw.imu.source;
    return dev;
}

// Every pose is a rendered frame's.
std::vector<fusion::PoseSample> truth_poses(const sim::SimCamera& camera) {
    std::vector<fusion::PoseSample> truth;
    truth.reserve(camera.truth().size());
    for (const auto& t : camera.truth())
        truth.push_back(truth_pose(t));
    return truth;
}

FollowerParams follower_params(const Config& cfg) {
    FollowerParams fp;
    fp.speed_mps = cfg.sim.route_speed_mps;
    fp.turn_rate_rps = cfg.sim.route_turn_rate_dps * M_PI / 180.0;
    return fp;
}

// --duration, or long enough for the route at the follower's speeds, three
// times over.
double time_limit_s(const SimOptions& opt, const Route& route, double route_m,
                    const FollowerParams& fp) {
    if (opt.duration_s > 0) return opt.duration_s;
    const double expected_s =
        3.0 + route_m / fp.speed_mps + (route.points.size() + 1) * M_PI / fp.turn_rate_rps;
    return 3.0 * expected_s + 10.0;
}

bool init_drive(const Config& cfg, SimHardware& hw) {
    const uint32_t period = static_cast<uint32_t>(1000000000LL / cfg.motors.pwm_frequency_hz);
    if (hw.left.init(period) < 0 || hw.right.init(period) < 0) {
        std::fprintf(stderr, "suelo sim: motors: PWM setup failed\n");
        return false;
    }
    hw.drive = std::make_unique<drivers::DifferentialDrive>(hw.left, hw.right, drive_params(cfg));
    return true;
}

// Runs the loops until the route is done (and settled), the time limit, or
// a stop signal, on the simulated clock or on threads on the real one.
// 0, or a negative errno when the loops cannot start (reported).
struct SimRun {
    const SimOptions& opt;
    const Route& route;
    bool drive_route;
    hal::Clock& clock;
    hal::Clock& wall;
    hal::TimeNs t0, end;
    const Robot& robot;
    const RouteFollower& follower;
    sim::SimWorld& world;
    hal::StopSignals& stop_signals;
    bool interrupted = false;
    hal::TimeNs next_progress = 0, done_at = 0;

    void progress() {
        const hal::TimeNs now = clock.now();
        if (opt.quiet || now < next_progress) return;
        next_progress += 5 * hal::kNsPerSec;
        std::fprintf(stderr, "suelo sim: %5.1f s simulated, waypoint %zu/%zu, %.3f m driven\n",
                     1e-9 * double(now - t0),
                     std::min(follower.next_index() + 1, route.points.size()), route.points.size(),
                     world.distance());
    }
    bool finished() {
        const hal::TimeNs now = clock.now();
        if (now >= end) return true;
        if (stop_signals.taken() > 0) interrupted = true;
        if (interrupted) return true;
        if (opt.duration_s > 0 || !drive_route) return false;
        if (robot.route_done() && done_at == 0) done_at = now;
        return done_at != 0 && now - done_at > 300 * hal::kNsPerMs;  // let it settle
    }
    int run(Scheduler& sched, bool lock_memory) {
        next_progress = t0 + 5 * hal::kNsPerSec;
        if (!opt.realtime) {
            while (!finished()) {
                sched.run_until(clock.now() + 50 * hal::kNsPerMs);
                progress();
            }
            return 0;
        }
        if (const int r = sched.start(lock_memory); r < 0) {
            std::fprintf(stderr, "suelo sim: cannot start the loops: %s\n", std::strerror(-r));
            return r;
        }
        while (!finished()) {
            wall.sleep_until(wall.now() + 50 * hal::kNsPerMs);
            progress();
        }
        sched.stop();
        return 0;
    }
};

// Eq. 6.1, the ATE and the final heading error of the estimate against the
// truth at the same times (every pose is a rendered frame's).
void score_against_truth(const std::vector<fusion::PoseSample>& est,
                         const std::vector<fusion::PoseSample>& truth, SimSummary& sum) {
    if (est.empty() || truth.empty()) return;
    double se = 0;
    size_t j = 0, matched = 0;
    for (const auto& p : est) {
        while (j < truth.size() && truth[j].t < p.t)
            ++j;
        if (j == truth.size() || truth[j].t != p.t) continue;
        se += (p.x - truth[j].x) * (p.x - truth[j].x) + (p.y - truth[j].y) * (p.y - truth[j].y);
        ++matched;
    }
    const auto& e = est.back();
    const auto& t = truth.back();
    sum.ate_mm = matched ? 1e3 * std::sqrt(se / matched) : 0;
    sum.end_gap_mm = 1e3 * std::hypot(e.x - t.x, e.y - t.y);
    sum.true_gap_mm = 1e3 * std::hypot(t.x, t.y);
    sum.loop_error_pct = loop_error_pct(sum.distance_m, 1e-3 * sum.end_gap_mm);
    sum.yaw_error_deg = std::fabs(std::remainder(e.yaw - t.yaw, 2 * M_PI)) * 180.0 / M_PI;
}

// The estimate at every return to the start: per lap, the truth's closest
// approach to the start within half a lap of the lap's end; the odometry's
// and (with a map) the map pose's error there.
void score_returns(const std::vector<fusion::PoseSample>& est,
                   const std::vector<fusion::PoseSample>& truth, int laps, SimSummary& sum) {
    // Nothing driven (route none): no lap to find, and d / 0 would overflow.
    if (laps < 1 || truth.empty() || est.size() != truth.size() || !(sum.distance_m > 0)) return;
    const double lap_m = sum.distance_m / laps;
    std::vector<size_t> best(static_cast<size_t>(laps), SIZE_MAX);
    double d = 0;
    for (size_t i = 1; i < truth.size(); ++i) {
        d += std::hypot(truth[i].x - truth[i - 1].x, truth[i].y - truth[i - 1].y);
        const long k = std::lround(d / lap_m) - 1;  // the lap whose end is nearest
        if (k < 0 || k >= laps || est[i].t != truth[i].t) continue;
        size_t& b = best[static_cast<size_t>(k)];
        if (b == SIZE_MAX ||
            std::hypot(truth[i].x, truth[i].y) < std::hypot(truth[b].x, truth[b].y))
            b = i;
    }
    for (size_t i : best) {
        if (i == SIZE_MAX) continue;
        sum.return_odometry_mm.push_back(1e3 *
                                         std::hypot(est[i].x - truth[i].x, est[i].y - truth[i].y));
        if (est[i].mapped)
            sum.return_map_mm.push_back(
                1e3 * std::hypot(est[i].map_x - truth[i].x, est[i].map_y - truth[i].y));
    }
}

// The map-corrected poses' ATE (those that have one).
double map_ate_mm(const std::vector<fusion::PoseSample>& est,
                  const std::vector<fusion::PoseSample>& truth) {
    double se = 0;
    size_t n = 0;
    for (size_t i = 0; i < est.size() && i < truth.size(); ++i)
        if (est[i].mapped && est[i].t == truth[i].t) {
            se += std::pow(est[i].map_x - truth[i].x, 2) + std::pow(est[i].map_y - truth[i].y, 2);
            ++n;
        }
    return n ? 1e3 * std::sqrt(se / static_cast<double>(n)) : 0;
}

// The fastest speed and turn rate of the truth, each over >= 50 ms.
void peak_rates(const std::vector<fusion::PoseSample>& truth, SimSummary& sum) {
    for (size_t i = 0, j = 0; i < truth.size(); ++i) {
        while (j < i && truth[i].t - truth[j + 1].t >= 50 * hal::kNsPerMs)
            ++j;
        const double dt = 1e-9 * static_cast<double>(truth[i].t - truth[j].t);
        if (dt < 0.05) continue;
        const double v = std::hypot(truth[i].x - truth[j].x, truth[i].y - truth[j].y) / dt;
        const double w =
            std::fabs(std::remainder(truth[i].yaw - truth[j].yaw, 2 * M_PI)) * 180.0 / M_PI / dt;
        sum.peak_speed_mps = std::max(sum.peak_speed_mps, v);
        sum.peak_turn_dps = std::max(sum.peak_turn_dps, w);
    }
}

void fill_pipeline_summary(const PipelineStats& ps, SimSummary& sum) {
    sum.frames = ps.frames;
    sum.skipped = ps.skipped;
    sum.invalid_motion = ps.invalid_motion;
    sum.predicted = ps.predicted;
    sum.degraded = vo_degraded(ps);
    // The firmware's own time (decode + VO): the rest is the simulator's.
    const ThesisRates r = thesis_rates(ps, frame_work_s(ps), sum.sim_s);
    sum.fps = r.fps;
    sum.realtime_ratio = r.realtime_ratio;
    sum.decode_ms = r.decode_ms;
    sum.vo_ms = r.vo_ms;
}

// The summary of a run that has ended: its times and distance, the estimate
// scored against the truth (returned: every rendered frame's pose), the
// pipeline's counts and rates.
std::vector<fusion::PoseSample> summarize_run(const SimRun& run, SimHardware& hw, Robot& robot,
                                              const std::vector<fusion::PoseSample>& est,
                                              hal::TimeNs wall0, SimSummary& sum) {
    sum.wall_s = 1e-9 * double(run.wall.now() - wall0);
    sum.sim_s = 1e-9 * double(run.clock.now() - run.t0);
    sum.completed =
        !run.interrupted && (!run.drive_route || run.opt.duration_s > 0 || robot.route_done());
    sum.closed_loop = !run.interrupted && run.drive_route && robot.route_done();
    sum.interrupted = run.interrupted;
    sum.distance_m = hw.world.distance();
    std::vector<fusion::PoseSample> truth = truth_poses(hw.camera);
    score_against_truth(est, truth, sum);
    score_returns(est, truth, run.opt.laps, sum);
    sum.map_ate_mm = map_ate_mm(est, truth);
    peak_rates(truth, sum);
    fill_pipeline_summary(robot.pipeline().stats(), sum);
    return truth;
}

void summarize_map(const MapWorker& map, const PipelineStats& st, SimSummary& sum) {
    sum.mapped = true;
    sum.map = map_summary(map, st, sum.distance_m, sum.wall_s);
}

// The recording's end; false when it stopped early (a full disk: said why).
bool close_recorder(Recorder& recorder, const SimOptions& opt, SimSummary& sum) {
    const bool failed = recorder.close() < 0;
    const RecorderStats rs = recorder.stats();
    sum.recorded_frames = rs.frames;
    sum.record_drops = rs.frames_dropped + rs.imu_dropped + rs.mag_dropped;
    if (failed)
        std::fprintf(stderr, "suelo sim: --record %s: incomplete, %llu frames recorded (%s)\n",
                     opt.record.c_str(), static_cast<unsigned long long>(rs.frames),
                     rs.stopped ? "stopped at the first failed write" : "write error");
    return !failed;
}

bool write_plot(const SimOptions& opt, const SimSummary& sum, const Route& route, bool drive_route,
                const std::vector<fusion::PoseSample>& truth,
                const std::vector<fusion::PoseSample>& est) {
    std::vector<Series> series;
    Series r{"route", "#bbbbbb", {{0, 0}}};
    for (const auto& w : route.points)
        r.points.push_back(XY{w.x, w.y});
    if (drive_route) series.push_back(r);
    Series t{"truth", "#222222", {}}, e{"estimate", "#d62728", {}};
    for (const auto& p : truth)
        t.points.push_back(XY{p.x, p.y});
    for (const auto& p : est)
        e.points.push_back(XY{p.x, p.y});
    series.push_back(t);
    series.push_back(e);
    if (write_trajectory_svg(opt.plot, "suelo sim: " + sum.route, series)) return true;
    std::fprintf(stderr, "suelo sim: %s: cannot write the plot\n", opt.plot.c_str());
    return false;
}

bool write_map_tum(const std::string& path, const std::vector<fusion::PoseSample>& est) {
    DurableFile f;
    std::string error;
    if (f.open(path, error)) {
        std::fprintf(f.stream(), "# suelo sim, map-corrected\n# t x y z qx qy qz qw\n");
        for (const auto& p : est)
            write_map_tum_line(f.stream(), p);
        if (f.commit(error)) return true;
    }
    std::fprintf(stderr, "suelo sim: %s\n", error.c_str());
    return false;
}

// The truth next to a recording, so that its replays are scored against it.
bool record_truth(const std::string& dir, const std::vector<fusion::PoseSample>& truth) {
    std::vector<hal::GroundTruthPose> poses;
    for (const auto& p : truth)
        poses.push_back(hal::GroundTruthPose{p.t, p.x, p.y, 0.0, p.yaw});
    std::string error;
    if (hal::write_groundtruth(dir, poses, error) == 0) return true;
    std::fprintf(stderr, "suelo sim: --record: %s\n", error.c_str());
    return false;
}

// --trajectory, --truth, --map-trajectory and --plot.
bool write_files(const SimOptions& opt, const SimSummary& sum, const Route& route, bool drive_route,
                 const std::vector<fusion::PoseSample>& truth,
                 const std::vector<fusion::PoseSample>& est) {
    if (!opt.trajectory.empty() && !write_tum(opt.trajectory, "estimate", est)) return false;
    if (!opt.truth.empty() && !write_tum(opt.truth, "truth", truth)) return false;
    if (!opt.map.trajectory.empty() && !write_map_tum(opt.map.trajectory, est)) return false;
    return opt.plot.empty() || write_plot(opt, sum, route, drive_route, truth, est);
}

// The floor map, when asked for, on its thread beside the robot's loops.
// False (printed) when it cannot be opened.
bool start_map(const SimOptions& opt, const Config& cfg, const RobotParams& rp, Robot& robot,
               std::unique_ptr<MapWorker>& map) {
    if (!opt.map.wanted()) return true;
    map = open_map(opt.map, cfg, rp.pipeline, opt.realtime, "suelo sim");
    if (!map) return false;
    robot.set_map(map.get());
    map->start();
    return true;
}

// After the loops: the motors stopped and the pipeline flushed; the
// recording and the map closed; the run scored against the truth; the
// files written. 0, or 1 (printed).
int finish_sim(const SimRun& run, SimHardware& hw, Robot& robot, SimLinks& links, MapWorker* map,
               const std::vector<fusion::PoseSample>& est, hal::TimeNs wall0, double limit_s,
               SimSummary& sum) {
    const SimOptions& opt = run.opt;
    if (run.interrupted && !opt.quiet) std::fprintf(stderr, "suelo sim: interrupted\n");
    robot.stop_motors();
    robot.flush();
    const bool record_ok = !links.recorder || close_recorder(*links.recorder, opt, sum);
    if (map && close_map(*map, opt.map, "suelo sim") != 0) return 1;
    const std::vector<fusion::PoseSample> truth = summarize_run(run, hw, robot, est, wall0, sum);
    if (map) summarize_map(*map, robot.pipeline().stats(), sum);
    const bool truth_ok = !links.recorder || !record_ok || record_truth(opt.record, truth);

    // The loops' timing means something on the real clock only.
    if (!opt.quiet && opt.realtime)
        std::fprintf(stderr, "suelo sim: %s\n", robot.status_line().c_str());
    if (!write_files(opt, sum, run.route, run.drive_route, truth, est)) return 1;
    if (!sum.completed && !run.interrupted)
        std::fprintf(stderr, "suelo sim: the route was not completed in %.0f s\n", limit_s);
    return (sum.completed || run.interrupted) && record_ok && truth_ok ? 0 : 1;
}

}  // namespace

int run_sim(const SimOptions& opt, const Config& cfg, SimSummary& sum) {
    hal::StopSignals signals;  // first: before any thread
    Route route;
    const bool drive_route = opt.route != "none";
    if (!load_sim_route(opt, route, sum)) return 1;
    sim::FloorRaster floor;
    if (!load_floor(cfg, floor)) return 1;
    const hal::TimeNs t0 = hal::kNsPerSec;
    SimClocks clocks(opt.realtime, t0);
    hal::Clock& clock = clocks.clock;
    hal::LinuxClock& wall = clocks.wall;

    SimHardware hw(cfg, floor, clock, t0);
    if (!init_drive(cfg, hw)) return 1;
    const FollowerParams fp = follower_params(cfg);
    RouteFollower follower(route, fp);
    RobotParams rp = robot_params(cfg, hw.cp.geometry, hw.cp.width, hw.cp.height);
    rp.telemetry.serial_format = StreamFormat::kText;  // the "serial port" is stdout here
    SimLinks links;
    if (!open_links(cfg, opt, links)) return 1;
    const RobotDevices dev =
        sim_devices(hw, links, opt, drive_route ? &follower : nullptr, clocks.utc);
    Collect collect;
    Robot robot(rp, clock, wall, dev, &collect);
    std::unique_ptr<MapWorker> map;
    if (!start_map(opt, cfg, rp, robot, map)) return 1;
    Scheduler sched(clock);
    robot.add_loops(sched);
    if (const int r = hw.camera.start(); r < 0) {
        std::fprintf(stderr, "suelo sim: the camera: %s\n", std::strerror(-r));
        return 1;
    }

    const double limit_s = time_limit_s(opt, route, sum.route_m, fp);
    if (!opt.quiet)
        std::fprintf(stderr, "suelo sim: route %s (%.3f m, %zu waypoints), %s clock\n",
                     sum.route.c_str(), sum.route_m, route.points.size(),
                     opt.realtime ? "real" : "simulated");
    const hal::TimeNs wall0 = wall.now();
    const hal::TimeNs end = t0 + static_cast<hal::TimeNs>(limit_s * 1e9);
    SimRun run{opt, route, drive_route, clock, wall, t0, end, robot, follower, hw.world, signals};
    if (run.run(sched, cfg.scheduler.lock_memory) < 0) return 1;
    return finish_sim(run, hw, robot, links, map.get(), collect.poses, wall0, limit_s, sum);
}

namespace {

void print_mm_list(const char* what, const std::vector<double>& mm, FILE* out) {
    double worst = 0;
    std::fprintf(out, "%s", what);
    for (double v : mm) {
        std::fprintf(out, " %.2f", v);
        worst = std::max(worst, v);
    }
    std::fprintf(out, " mm (worst %.2f)\n", worst);
}

}  // namespace

// With more than one lap, or a map: the error at every return to the start.
void print_returns(const SimSummary& s, FILE* out) {
    if (s.return_odometry_mm.size() < 2 && !s.mapped) return;
    print_mm_list("returns       odometry", s.return_odometry_mm, out);
    if (!s.mapped) return;
    print_mm_list("              map     ", s.return_map_mm, out);
    std::fprintf(out, "map ATE       %.2f mm RMS over the map-corrected poses\n", s.map_ate_mm);
}

void print_sim_summary(const SimSummary& s, FILE* out) {
    std::fprintf(
        out,
        "route         %s, %.3f m; driven %.3f m in %.1f s simulated (%.1f s wall, %.1fx)%s\n"
        "frames        %llu (skipped %llu, no motion %llu, predicted %llu)\n"
        "loop error    %.3f %% (thesis Eq. 6.1, gap = estimated vs true end: %.2f mm)\n"
        "true end      %.2f mm from the start (%s)\n"
        "ATE           %.2f mm RMS over every pose\n"
        "final yaw     %.2f deg error\n"
        "frames/s      %.0f (thesis Eq. 6.2, decode + VO time)\n"
        "realtime      %.2f %% (thesis Eq. 6.3: firmware time / simulated time)\n"
        "ms/frame      decode %.3f, vo %.3f\n"
        "%s",
        s.route.c_str(), s.route_m, s.distance_m, s.sim_s, s.wall_s,
        s.wall_s > 0 ? s.sim_s / s.wall_s : 0.0,
        s.interrupted ? " - interrupted"
        : s.completed ? ""
                      : " - NOT COMPLETED",
        static_cast<unsigned long long>(s.frames), static_cast<unsigned long long>(s.skipped),
        static_cast<unsigned long long>(s.invalid_motion),
        static_cast<unsigned long long>(s.predicted), s.loop_error_pct, s.end_gap_mm, s.true_gap_mm,
        s.closed_loop
            ? "the robot closed the loop on its estimate"
            : "the route was not finished: no closed loop, the loop error is not Eq. 6.1's",
        s.ate_mm, s.yaw_error_deg, s.fps, s.realtime_ratio, s.decode_ms, s.vo_ms,
        s.recorded_frames ? "" : "");
    std::fprintf(out, "peak          %.3f m/s, %.0f deg/s (truth, over 50 ms)\n", s.peak_speed_mps,
                 s.peak_turn_dps);
    print_vo_degraded(s.degraded, out);
    print_returns(s, out);
    if (s.mapped) print_map_summary(s.map, out);
    if (s.recorded_frames)
        std::fprintf(out, "recorded      %llu frames (dropped: %llu samples)\n",
                     static_cast<unsigned long long>(s.recorded_frames),
                     static_cast<unsigned long long>(s.record_drops));
}

}  // namespace suelo
