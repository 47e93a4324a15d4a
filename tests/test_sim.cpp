// The simulator (hal/sim): the world's kinematics from the L298N lines, the
// IMU emulators read by the real drivers, the camera's frames, and the whole
// firmware driving a small circuit on its own estimate (suelo sim).
#include <cmath>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "app/laptop/sim_runner.h"
#include "app/replay_runner.h"
#include "dataset/recorder.h"
#include "drivers/chip_imu_source.h"
#include "drivers/imu_chips.h"
#include "firmware/config/config.h"
#include "firmware/robot/route_follower.h"
#include "hal/emu/manual_clock.h"
#include "hal/sim/floor_texture.h"
#include "hal/sim/sim_camera.h"
#include "hal/sim/sim_imu.h"
#include "hal/sim/sim_world.h"
#include "tests/support/cmocka.h"
#include "tests/support/dataset.h"
#include "tests/support/util.h"

using namespace suelo;
using namespace suelo::sim;

namespace {

// A quarter of the camera's resolution, to keep the whole-firmware tests
// short (also under qemu); `camera_extra` adds [camera] lines.
Config small_sim_config(const std::string& camera_extra) {
    Config cfg;
    std::vector<ConfigError> errors;
    const bool ok = load_config_string(
        "[camera]\nwidth = 320\nheight = 240\nfx = 210\nfy = 210\ncx = 159.5\ncy = 119.5\n" +
            camera_extra +
            "[vo]\nmax_patches = 32\n[telemetry]\nudp_peer =\n[sim]\ntexture_size = 2048\n"
            "texel_mm = 0.2\nfeature_mm = 0.8\nroute_turn_rate_dps = 90\n",
        "test", cfg, errors);
    assert_true(ok);
    return cfg;
}

// A 160 x 120 sim camera (fast to render), 105 px focal length.
CameraParams small_camera() {
    CameraParams p;
    p.width = 160;
    p.height = 120;
    p.geometry.fx = p.geometry.fy = 105;
    p.geometry.cx = 79.5;
    p.geometry.cy = 59.5;
    return p;
}

struct Bridge {
    Bridge(SimWorld& w, hal::Clock& c)
        : in{{w, c, 0}, {w, c, 1}, {w, c, 2}, {w, c, 3}}, en{{w, c, 0}, {w, c, 1}} {
        en[0].set_period_ns(1000000);
        en[1].set_period_ns(1000000);
        en[0].enable(true);
        en[1].enable(true);
    }
    // Signed duties, as the L298N inputs would carry them.
    void drive(double left, double right) {
        in[0].set(left > 0);
        in[1].set(left < 0);
        in[2].set(right > 0);
        in[3].set(right < 0);
        en[0].set_duty_ns(static_cast<uint32_t>(std::fabs(left) * 1000000));
        en[1].set_duty_ns(static_cast<uint32_t>(std::fabs(right) * 1000000));
    }
    SimLine in[4];
    SimPwm en[2];
};

WorldParams ideal() {
    WorldParams p;
    p.left_scale = p.right_scale = 1.0;
    p.slip = 0.0;
    return p;
}

}  // namespace

static void test_world_follows_the_bridge_inputs(void**) {
    hal::ManualClock clock(hal::kNsPerSec);
    SimWorld world(ideal(), clock.now());
    Bridge b(world, clock);
    b.drive(0.5, 0.5);  // 50 % forward: 0.15 m/s after the motor lag
    clock.advance(2 * hal::kNsPerSec);
    BodyState s = world.at(clock.now());
    assert_float_equal(s.v, 0.15, 1e-6);
    assert_float_equal(s.omega, 0.0, 1e-12);
    // x = v (t - tau (1 - e^-t/tau)) for a first-order lag, tau = 60 ms.
    assert_float_equal(s.x, 0.15 * (2.0 - 0.06), 0.15 * 0.002);
    assert_float_equal(s.y, 0.0, 1e-12);
    // In place: left back, right forward: omega = 2 * 0.15 / 0.12 m.
    b.drive(-0.5, 0.5);
    clock.advance(hal::kNsPerSec);
    s = world.at(clock.now());
    assert_float_equal(s.v, 0.0, 1e-6);
    assert_float_equal(s.omega, 2.5, 1e-5);
    // Equal inputs stop the motor (L298N), and so does a zero enable.
    b.in[0].set(true);
    b.in[1].set(true);
    b.en[1].set_duty_ns(0);
    clock.advance(hal::kNsPerSec);
    s = world.at(clock.now());
    assert_float_equal(s.v, 0.0, 1e-6);
    assert_float_equal(s.omega, 0.0, 1e-5);
    // The history interpolates between its 1 ms steps.
    const BodyState a = world.at(clock.now() - 500 * hal::kNsPerMs);
    const BodyState m = world.at(clock.now() - 500 * hal::kNsPerMs + 500 * hal::kNsPerUs);
    const BodyState c = world.at(clock.now() - 499 * hal::kNsPerMs);
    assert_float_equal(m.yaw, 0.5 * (a.yaw + c.yaw), 1e-12);
    assert_true(world.distance() > 0.28);
}

static void test_imu_emulators_through_the_real_drivers(void**) {
    hal::ManualClock clock(hal::kNsPerSec);
    SimWorld world(ideal(), clock.now());
    Bridge b(world, clock);
    ImuParams ip;
    ip.gyro_noise_dps = 0;
    ip.accel_noise_g = 0;
    SimImuBus bus(ip, world, clock);
    drivers::L3gd20h gyro(bus, clock);
    drivers::Lsm303Accel accel(bus, clock);
    drivers::Lsm303Mag mag(bus, clock);
    drivers::ChipImuSource imu(gyro, accel, mag, clock);
    b.drive(-0.2, 0.2);  // turning in place: 1 rad/s
    hal::ImuSample s{};
    int got = 0;
    hal::MagSample m{};
    int mags = 0;
    for (int i = 0; i < 300; ++i) {  // 3 s of the 100 Hz IMU loop
        clock.advance(10 * hal::kNsPerMs);
        hal::ImuSample x;
        if (imu.poll(x) == 1) {
            s = x;
            ++got;
        }
        if (imu.poll_mag(m) == 1) ++mags;
    }
    assert_in_range(got, 250, 290);  // 95 Hz, after the chips' start-up
    assert_in_range(mags, 70, 90);   // 30 Hz
    const double bias_z = ip.gyro_bias_dps[2] * M_PI / 180.0;
    const double lsb = 0.070 * M_PI / 180.0;
    assert_float_equal(s.gyro[2], 1.0 + bias_z, lsb);
    assert_float_equal(s.gyro[0], ip.gyro_bias_dps[0] * M_PI / 180.0, lsb);
    assert_true(s.accel_valid);
    assert_float_equal(s.accel[2], 9.80665 * (1.0 + ip.accel_bias_g[2]), 0.02);
    // The field turns with the robot: its horizontal magnitude stays.
    const double h = std::hypot(m.field[0] - ip.mag_hard_iron[0] - 0.6 * 0.03 * 0.4,
                                m.field[1] - ip.mag_hard_iron[1] - 0.3 * 0.03 * 0.4);
    assert_float_equal(h, ip.mag_horizontal_gauss, 0.01);
    const auto health = imu.health();
    assert_true(health.gyro.healthy());
    assert_true(health.accel.healthy());
    assert_true(health.mag.healthy());
}

// sim.imu_delay_ms: the chips measure the body that long before the sample
// is stamped, so a turn shows up in the gyro that much later.
static hal::TimeNs first_turning_sample(hal::TimeNs delay) {
    hal::ManualClock clock(hal::kNsPerSec);
    SimWorld world(ideal(), clock.now());
    Bridge b(world, clock);
    ImuParams ip;
    ip.gyro_noise_dps = 0;
    ip.delay_ns = delay;
    SimImuBus bus(ip, world, clock);
    drivers::L3gd20h gyro(bus, clock);
    drivers::Lsm303Accel accel(bus, clock);
    drivers::Lsm303Mag mag(bus, clock);
    drivers::ChipImuSource imu(gyro, accel, mag, clock);
    const hal::TimeNs turn_at = clock.now() + 500 * hal::kNsPerMs;
    for (int i = 0; i < 200; ++i) {  // 2 s of the 100 Hz IMU loop
        if (clock.now() >= turn_at) b.drive(-0.2, 0.2);
        clock.advance(10 * hal::kNsPerMs);
        hal::ImuSample x;
        if (imu.poll(x) == 1 && x.gyro[2] > 0.5) return x.t - turn_at;
    }
    return -1;
}

static void test_imu_delay_stamps_the_motion_late(void**) {
    const hal::TimeNs on_time = first_turning_sample(0);
    const hal::TimeNs late = first_turning_sample(100 * hal::kNsPerMs);
    assert_true(on_time > 0 && late > 0);
    assert_in_range(late - on_time, 90 * hal::kNsPerMs, 110 * hal::kNsPerMs);
}

static void test_camera_frames(void**) {
    hal::ManualClock clock(hal::kNsPerSec);
    SimWorld world(ideal(), clock.now());
    const FloorRaster floor = FloorRaster::procedural(FloorTexture(3, 0.0004), 1024, 0.0001);
    CameraParams p = small_camera();
    p.mjpeg = false;
    SimCamera cam(p, world, floor, clock, clock.now() + 5 * hal::kNsPerMs);
    hal::Frame f;
    assert_int_equal(cam.dequeue(f, 0), -ENODEV);  // not started
    assert_int_equal(cam.start(), 0);
    assert_int_equal(cam.dequeue(f, 0), -EAGAIN);             // not due yet
    assert_int_equal(cam.dequeue(f, 20 * hal::kNsPerMs), 0);  // waits on the clock
    assert_int_equal(f.timestamp, hal::kNsPerSec + 5 * hal::kNsPerMs);
    assert_int_equal(clock.now(), f.timestamp);
    assert_true(f.format == hal::PixelFormat::kGrey8);
    assert_int_equal(f.bytes, 160 * 120);
    // Textured: a good spread of grey levels; darker corners (vignetting).
    double sum = 0, sq = 0;
    for (size_t i = 0; i < f.bytes; ++i) {
        sum += f.data[i];
        sq += double(f.data[i]) * f.data[i];
    }
    const double mean = sum / f.bytes, sd = std::sqrt(sq / f.bytes - mean * mean);
    assert_true(mean > 60 && mean < 200);
    assert_true(sd > 10);
    // Frames come every 1/90 s; a clock that jumped drops the frames it skipped.
    const uint32_t seq0 = f.sequence;
    clock.advance(50 * hal::kNsPerMs);
    assert_int_equal(cam.dequeue(f, 0), 0);
    assert_int_equal(f.sequence, seq0 + 4);  // the newest due frame; 3 dropped
    assert_int_equal(cam.truth().size(), 2);
    // MJPEG, as the UVC camera sends it.
    CameraParams pj = p;
    pj.mjpeg = true;
    SimCamera camj(pj, world, floor, clock, clock.now() + hal::kNsPerMs);
    assert_int_equal(camj.start(), 0);
    assert_int_equal(camj.dequeue(f, 10 * hal::kNsPerMs), 0);
    assert_true(f.format == hal::PixelFormat::kMjpeg);
    assert_true(f.bytes > 500 && f.bytes < 160 * 120);
    assert_int_equal(f.data[0], 0xff);
    assert_int_equal(f.data[1], 0xd8);
}

// A stall that never ends (stall_s >= stall_every_s: the config refuses
// it, this is the camera's own guard) keeps no call from returning: each
// skips the frames due up to now and says -EAGAIN, the clock goes on.
static void test_endless_stall_never_hangs_dequeue(void**) {
    hal::ManualClock clock(hal::kNsPerSec);
    SimWorld world(ideal(), clock.now());
    const FloorRaster floor = FloorRaster::procedural(FloorTexture(3, 0.0004), 256, 0.0001);
    CameraParams p = small_camera();
    p.mjpeg = false;
    p.stall_every_s = 0.1;
    p.stall_s = 0.2;
    SimCamera cam(p, world, floor, clock, clock.now());
    assert_int_equal(cam.start(), 0);
    hal::Frame f;
    int frames = 0;
    for (int k = 0; k < 100; ++k) {  // 5 s
        if (cam.dequeue(f, 50 * hal::kNsPerMs) == 0) ++frames;
        clock.advance(50 * hal::kNsPerMs);
    }
    assert_true(frames >= 1 && frames <= 3);  // in the first 0.1 s: then the stall begins
    assert_true(clock.now() > 5 * hal::kNsPerSec);
}

static void test_floor_tiles_and_relief(void**) {
    const FloorRaster floor = FloorRaster::procedural(FloorTexture(3, 0.0004), 256, 0.0001);
    const FloorRaster tiles = floor.tiled(40);  // 4 mm tiles
    double tile_diff = 0, floor_diff = 0;
    for (int i = 0; i < 200; ++i) {
        const float x = 0.0001f * (3 + i % 17) + 0.00003f, y = 0.0001f * (5 + i / 17);
        tile_diff = std::fmax(tile_diff, std::fabs(tiles.at(x, y) - tiles.at(x + 0.004f, y)));
        tile_diff = std::fmax(tile_diff, std::fabs(tiles.at(x, y) - tiles.at(x, y + 0.008f)));
        floor_diff = std::fmax(floor_diff, std::fabs(floor.at(x, y) - floor.at(x + 0.004f, y)));
        assert_float_equal(tiles.at(x, y), floor.at(x, y), 1e-3);  // the first tile is the floor
    }
    assert_true(tile_diff < 0.02);  // periodic
    assert_true(floor_diff > 20);   // the floor itself is not
    // Relief: within +-1.5 mm, using its range, smooth at the texel scale.
    const FloorRelief relief(7, 0.0015, 0.015);
    assert_true(FloorRelief().flat());
    float lo = 1, hi = -1, step = 0;
    for (int i = 0; i < 10000; ++i) {
        const float x = 0.0005f * (i % 100), y = 0.0005f * (i / 100);
        const float h = relief.height_at(x, y);
        lo = std::fmin(lo, h);
        hi = std::fmax(hi, h);
        step = std::fmax(step, std::fabs(relief.height_at(x + 0.0001f, y) - h));
    }
    assert_true(lo >= -0.0015f && hi <= 0.0015f);
    assert_true(lo < -0.0008f && hi > 0.0008f);
    assert_true(step < 0.0001f);  // < 0.1 mm per 0.1 mm texel
    // The camera sees it: the same pose renders another picture over bumps.
    hal::ManualClock clock(hal::kNsPerSec);
    SimWorld world(ideal(), clock.now());
    CameraParams p = small_camera();
    p.geometry.height_m = 0.055;
    p.mjpeg = false;
    p.noise = 0;
    p.exposure_drift = 0;
    const FloorRaster big = FloorRaster::procedural(FloorTexture(3, 0.0004), 1024, 0.0001);
    CameraParams pr = p;
    pr.relief_m = 0.0015;
    SimCamera flat(p, world, big, clock, clock.now()), bumpy(pr, world, big, clock, clock.now());
    assert_int_equal(flat.start(), 0);
    assert_int_equal(bumpy.start(), 0);
    hal::Frame a, b;
    assert_int_equal(flat.dequeue(a, 0), 0);
    std::vector<uint8_t> first(a.data, a.data + a.bytes);
    assert_int_equal(bumpy.dequeue(b, 0), 0);
    int differ = 0;
    for (size_t i = 0; i < b.bytes; ++i)
        differ += std::abs(int(first[i]) - int(b.data[i])) > 2;
    assert_true(differ > 1000);  // of 19200 pixels
}

static void test_follower_steers_back_from_far_off_the_side(void**) {
    // Overshooting a fast turn can leave the robot centimetres off the next
    // side, aimed along it: it must drive back onto it, not stand still
    // between "turn in place" and "too far off".
    Route r;
    r.points = {{0.20, 0.0}, {0.0, 0.0}};
    FollowerParams fp;
    fp.speed_mps = 0.2;
    RouteFollower follower(r, fp);
    for (double off : {0.001, 0.008, 0.03}) {
        fusion::PoseSample pose;
        pose.x = 0.05;
        pose.y = off;  // left of the side, heading along it
        const drivers::DriveCommand c = follower.update(pose);
        assert_true(c.v > 0.0);
        assert_true(c.omega < 0.0);  // back to the right, onto the side
    }
}

static void test_routes(void**) {
    Route r;
    std::string error;
    assert_true(load_route("rect", r, error));
    assert_int_equal(r.points.size(), 4);
    assert_float_equal(r.length(), 0.64, 1e-12);
    assert_float_equal(r.points[0].x, 0.20, 1e-12);
    assert_float_equal(r.points[1].y, 0.12, 1e-12);
    assert_true(load_route("triangle-30", r, error));
    assert_float_equal(r.length(), 0.60 + std::hypot(0.3, 0.3), 1e-9);
    assert_true(load_route("trapezoid", r, error));
    assert_float_equal(r.points[1].x, 0.17, 1e-9);  // top base 14 cm, centred, 11 cm up
    assert_float_equal(r.points[1].y, 0.11, 1e-9);
    assert_float_equal(r.points[2].x, 0.03, 1e-9);
    assert_false(load_route("hexagon", r, error));
    assert_true(test::contains(error, "neither a built-in route"));
    test::TempDir dir;
    test::write_file(dir.file("bad.txt"), "# waypoints\n0.1 0\n0.1 zero\n");
    assert_false(load_route(dir.file("bad.txt"), r, error));
    assert_true(test::contains(error, "bad.txt:3: expected 'x y' in metres"));
}

static void test_a_run_cut_short_is_no_closed_loop(void**) {
    // --duration ends the run as asked, but no route was driven to its end:
    // the summary must not call it a closed loop (thesis Eq. 6.1).
    const Config cfg = small_sim_config("");
    SimOptions so;
    so.route = "rect";
    so.duration_s = 0.5;
    so.quiet = true;
    SimSummary s;
    assert_int_equal(run_sim(so, cfg, s), 0);
    assert_true(s.completed);
    assert_false(s.closed_loop);
    char buf[4096] = "";
    FILE* f = fmemopen(buf, sizeof buf - 1, "w");
    assert_non_null(f);
    print_sim_summary(s, f);
    std::fclose(f);
    assert_true(test::contains(buf, "the route was not finished"));
    assert_false(test::contains(buf, "closed the loop"));
}

static void test_sim_drives_a_circuit_on_its_estimate(void**) {
    test::TempDir dir;
    // A small right triangle, 3 cm legs, at a quarter of the camera's
    // resolution to keep the test short (also under qemu).
    test::write_file(dir.file("tri.txt"), "0.03 0\n0.03 0.03\n0 0\n");
    const Config cfg = small_sim_config("");
    SimOptions so;
    so.route = dir.file("tri.txt");
    so.trajectory = dir.file("est.tum");
    so.truth = dir.file("truth.tum");
    so.plot = dir.file("plot.svg");
    so.quiet = true;
    SimSummary s;
    assert_int_equal(run_sim(so, cfg, s), 0);
    print_sim_summary(s, stdout);
    assert_true(s.completed);
    assert_true(s.closed_loop);
    assert_float_equal(s.route_m, 0.06 + std::hypot(0.03, 0.03), 1e-9);
    assert_float_equal(s.distance_m, s.route_m, 0.01);  // it went round once
    assert_true(s.frames > 500);
    assert_int_equal(s.skipped, 0);
    assert_true(s.ate_mm < 1.0);
    assert_true(s.end_gap_mm < 1.5);
    assert_true(s.yaw_error_deg < 1.0);
    assert_true(s.true_gap_mm < 6.0);  // turning in place on unequal wheels moves it a little
    assert_true(s.loop_error_pct < 1.5);
    assert_true(test::contains(test::read_file(so.plot), "estimate"));
    const std::string tum = test::read_file(so.truth);
    assert_true(test::contains(tum, "# t x y z qx qy qz qw"));
}

namespace {

std::vector<std::vector<double>> read_tum(const std::string& path) {
    std::vector<std::vector<double>> rows;
    std::istringstream in(test::read_file(path));
    std::string line;
    while (std::getline(in, line)) {
        if (line.empty() || line[0] == '#') continue;
        std::istringstream ls(line);
        std::vector<double> r(8);
        for (auto& v : r)
            ls >> v;
        rows.push_back(r);
    }
    return rows;
}

// A camera that always has a frame (for the recorder's queue).
class EndlessCamera final : public hal::Camera {
  public:
    int start() override { return 0; }
    int stop() override { return 0; }
    int dequeue(hal::Frame& f, hal::TimeNs) override {
        f.data = bytes;
        f.bytes = sizeof bytes;
        f.format = hal::PixelFormat::kMjpeg;
        f.timestamp = ++t;
        return 0;
    }
    int requeue(const hal::Frame&) override { return 0; }
    uint8_t bytes[100] = {0xff, 0xd8};
    hal::TimeNs t = 0;
};

}  // namespace

static void test_recorder_never_blocks_and_refuses_to_overwrite(void**) {
    test::TempDir dir;
    RecorderParams rp;
    rp.dir = dir.file("rec");
    rp.width = 64;
    rp.height = 64;
    Recorder rec(rp);
    EndlessCamera cam;
    hal::Camera& tap = rec.camera(cam);
    // No writer running: the 32 slots fill, then frames are dropped and
    // counted, and the camera's frames still go through at once.
    hal::Frame f;
    for (int i = 0; i < 40; ++i)
        assert_int_equal(tap.dequeue(f, 0), 0);
    assert_int_equal(rec.stats().frames_dropped, 40 - Recorder::kSlots);
    std::string error;
    assert_int_equal(rec.open(error), 0);
    assert_int_equal(rec.close(), 0);
    assert_int_equal(rec.stats().frames, Recorder::kSlots);  // the queued ones were written
    const std::string csv = test::read_file(rp.dir + "/mav0/cam0/data.csv");
    assert_true(test::contains(csv, "1,1.jpg\n"));
    assert_true(test::contains(test::read_file(rp.dir + "/mav0/cam0/data/32.jpg"), "\xff\xd8"));
    Recorder again(rp);
    assert_int_equal(again.open(error), -EEXIST);
    assert_true(test::contains(error, "never overwritten"));
}

static void test_sim_recording_replays_to_the_same_trajectory(void**) {
    test::TempDir dir;
    test::write_file(dir.file("line.txt"), "0.03 0\n0.03 0.02\n");
    const Config cfg = small_sim_config("k1 = -0.05\n");  // and a distorted lens
    SimOptions so;
    so.route = dir.file("line.txt");
    so.trajectory = dir.file("live.tum");
    so.record = dir.file("rec");
    so.quiet = true;
    SimSummary s;
    assert_int_equal(run_sim(so, cfg, s), 0);
    assert_true(s.recorded_frames > 400);
    assert_int_equal(s.recorded_frames, s.frames);
    assert_int_equal(s.record_drops, 0);
    ReplayOptions ro;
    ro.dataset = so.record;
    ro.trajectory = dir.file("replay.tum");
    ro.quiet = true;
    ReplaySummary rs;
    assert_int_equal(run_replay(ro, cfg, rs), 0);
    assert_int_equal(rs.frames, s.frames);
    const auto live = read_tum(so.trajectory), replay = read_tum(ro.trajectory);
    assert_int_equal(live.size(), replay.size());
    double worst = 0;
    for (size_t i = 0; i < live.size(); ++i) {
        assert_float_equal(live[i][0], replay[i][0], 1e-9);  // the same frames, same times
        worst = std::max(worst, std::hypot(live[i][1] - replay[i][1], live[i][2] - replay[i][2]));
    }
    std::printf("# live vs replay: %zu poses, largest difference %.6f mm\n", live.size(),
                1e3 * worst);
    // The same trajectory: the replay reads each sample when it was read live.
    assert_true(worst < 1e-9);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_world_follows_the_bridge_inputs),
        cmocka_unit_test(test_imu_emulators_through_the_real_drivers),
        cmocka_unit_test(test_imu_delay_stamps_the_motion_late),
        cmocka_unit_test(test_camera_frames),
        cmocka_unit_test(test_endless_stall_never_hangs_dequeue),
        cmocka_unit_test(test_floor_tiles_and_relief),
        cmocka_unit_test(test_routes),
        cmocka_unit_test(test_follower_steers_back_from_far_off_the_side),
        cmocka_unit_test(test_a_run_cut_short_is_no_closed_loop),
        cmocka_unit_test(test_sim_drives_a_circuit_on_its_estimate),
        cmocka_unit_test(test_recorder_never_blocks_and_refuses_to_overwrite),
        cmocka_unit_test(test_sim_recording_replays_to_the_same_trajectory),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
