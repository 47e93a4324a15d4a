// The robot firmware end to end on fakes: a recorded drive as the camera
// and IMU, an in-memory network to a "station", emulated motor lines.
// Checks what the station sees (ODOMETRY, HEARTBEAT, STATUSTEXT and the text
// lines), that a signed command moves the motors and the deadman stops them.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "dataset/euroc_dataset.h"
#include "dataset/replay_devices.h"
#include "firmware/config/camera_config.h"
#include "firmware/config/config.h"
#include "firmware/link/telemetry.h"
#include "firmware/robot/pipeline_config.h"
#include "firmware/robot/robot.h"
#include "hal/emu/manual_clock.h"
#include "hal/fake/fake_outputs.h"
#include "hal/fake/loopback_datagram.h"
#include "hal/linux/clock_linux.h"
#include "tests/support/alloc_counter.h"
#include "tests/support/cmocka.h"
#include "tests/support/dataset.h"
#include "tests/support/util.h"

using namespace suelo;

namespace {

// The robot's end of the in-memory network, which can be muted: the
// loopback fake allocates per datagram, the firmware must not.
class Tap final : public hal::Datagram {
  public:
    explicit Tap(hal::Datagram& d) : d_(d) {}
    ssize_t send(const uint8_t* buf, size_t len) override {
        return muted ? static_cast<ssize_t>(len) : d_.send(buf, len);
    }
    ssize_t receive(uint8_t* buf, size_t len, hal::Endpoint* from) override {
        return muted ? -EAGAIN : d_.receive(buf, len, from);
    }
    bool muted = false;

  private:
    hal::Datagram& d_;
};

struct Station {
    explicit Station(hal::Datagram& d) : link(d) {}
    // Reads everything waiting; sorts it by kind.
    void drain() {
        uint8_t buf[2048];
        for (;;) {
            const ssize_t n = link.receive(buf, sizeof buf, nullptr);
            if (n < 0) break;
            if (n == 0) continue;
            if (buf[0] == mavlink::kStx) {
                mavlink::Frame f;
                for (ssize_t i = 0; i < n; ++i) {
                    if (!parser.push(buf[i], f)) continue;
                    do {
                        if (f.msgid == 331) ++odometry;
                        if (f.msgid == 0) ++heartbeats;
                        if (f.msgid == 253) {
                            ++statustexts;
                            status_text.append(
                                reinterpret_cast<const char*>(f.payload + 1),
                                strnlen(reinterpret_cast<const char*>(f.payload + 1), 50));
                        }
                        if (f.msgid == 331) {
                            float x;
                            std::memcpy(&x, f.payload + 8, 4);
                            last_x = x;
                            last_quality = static_cast<int8_t>(f.payload[232]);
                        }
                    } while (parser.next(f));
                }
            } else {
                const std::string line(reinterpret_cast<char*>(buf), static_cast<size_t>(n));
                if (line.rfind("P ", 0) == 0) ++pose_lines;
                if (line.rfind("S ", 0) == 0) last_status_line = line;
            }
        }
    }
    void command(int16_t x, uint64_t ts, const mavlink::SigningKey* key) {
        uint8_t payload[mavlink::kMaxPayload] = {};
        payload[0] = static_cast<uint8_t>(x);
        payload[1] = static_cast<uint8_t>(x >> 8);
        payload[10] = 1;  // target system
        uint8_t frame[mavlink::kMaxFrame];
        const size_t n =
            mavlink::pack(frame, sizeof frame, 0, 255, 190, 69, payload, 11, key, 0, ts);
        link.send(frame, n);
    }
    hal::Datagram& link;
    mavlink::Parser parser;
    int odometry = 0, heartbeats = 0, statustexts = 0, pose_lines = 0;
    float last_x = 0;
    int last_quality = -1;
    std::string status_text, last_status_line;
};

// A recorded straight drive: 0.5 s at rest, then 3 cm/s, 3 s in all.
hal::EurocDataset straight_drive(const test::TempDir& dir) {
    test::DriveSpec d;
    d.duration_s = 3.0;
    d.rest_s = 0.5;
    d.speed = 0.03;
    d.yaw_rate = 0.0;
    test::write_dataset(dir.path(), d);
    hal::EurocDataset ds;
    std::string error;
    assert_true(hal::load_euroc(dir.path(), ds, error));
    return ds;
}

RobotParams robot_params_for(const hal::EurocDataset& ds) {
    RobotParams params;
    params.pipeline.width = ds.width;
    params.pipeline.height = ds.height;
    params.pipeline.vo.camera = ds.camera;
    params.pipeline.vo.selector.min_eigen = 50.0;
    params.pipeline.calibration_samples = 20;
    params.telemetry.udp_format = StreamFormat::kBoth;
    params.telemetry_rate_hz = 20;
    return params;
}

// The L298N's lines, emulated, and the two motors on them.
struct Motors {
    Motors() : left(in1, in2, ena, false), right(in3, in4, enb, false) {}
    hal::FakeGpioOutput in1, in2, in3, in4;
    hal::FakePwm ena, enb;
    drivers::L298nMotor left, right;
};

// The loops on the replay clock, a step at a time.
struct Steps {
    Scheduler& sched;
    hal::Clock& clock;
    void run_ms(int ms) { sched.run_until(clock.now() + ms * hal::kNsPerMs); }
};

// What the station has seen at 2 s: poses at 20 Hz for about 1.5 s of
// frames (the first frame is at ~0.0 s) in both formats, 1 Hz heartbeats,
// the status, the position of the truth.
void check_telemetry_at_2s(const Station& station) {
    assert_in_range(station.odometry, 30, 41);
    assert_int_equal(station.pose_lines, station.odometry);
    assert_int_equal(station.heartbeats, 2);
    assert_true(station.statustexts >= 2 * 5);  // each status is several 50-char chunks
    assert_true(test::contains(station.last_status_line, "calib=done"));
    assert_true(test::contains(station.last_status_line, "imu=100.0Hz"));
    assert_true(test::contains(station.last_status_line, "link=50.0Hz"));
    assert_true(test::contains(station.last_status_line, "cmd=signed"));
    assert_true(test::contains(station.last_status_line, " vo=ok "));  // a clean floor
    assert_true(test::contains(station.status_text, "frames="));
    // Truth at 2 s: 1.5 s at 3 cm/s = 4.5 cm.
    assert_float_equal(station.last_x, 0.045, 0.003);
    std::printf("# status: %s", station.last_status_line.c_str());
    assert_in_range(station.last_quality, 5, 100);  // share of max_patches that agreed
}

// Only a signed command of now moves the motors, and the deadman stops them
// when the station goes quiet.
void check_signed_commands(Station& station, Steps& steps, Motors& m,
                           const mavlink::SigningKey& key, uint64_t now_ts) {
    // Motors: still stopped. An unsigned command is dropped.
    assert_true(m.left.duty() == 0.0);
    station.command(1000, 0, nullptr);
    steps.run_ms(40);
    assert_true(m.left.duty() == 0.0);
    // A signed one drives both wheels forward at full command (0.15 m/s of
    // 0.30 m/s wheels: 50 % duty).
    // Stamped in 2015: more than a minute older than the robot's clock (the
    // one policy, suelo run's and suelo sim's).
    station.command(1000, 1, &key);
    steps.run_ms(40);
    assert_true(m.left.duty() == 0.0);
    station.command(1000, now_ts, &key);
    steps.run_ms(100);
    assert_float_equal(m.left.duty(), 0.5, 1e-9);
    assert_float_equal(m.right.duty(), 0.5, 1e-9);
    assert_true(m.in1.high() && m.in3.high());
    // Then the station goes quiet: the deadman stops them within 300 ms + one cycle.
    steps.run_ms(150);
    assert_true(m.left.duty() > 0.0);
    steps.run_ms(100);
    assert_true(m.left.duty() == 0.0);
    assert_true(m.right.duty() == 0.0);
    assert_int_equal(m.ena.duty_ns(), 0);
}

// The loops allocate nothing after start-up (frames, VO, telemetry,
// status, commands): the rest of the recording, the network muted. Then
// the command counters in the status line.
void check_no_allocations_to_the_end(Tap& tap, Scheduler& sched, const Robot& robot) {
    tap.muted = true;
    const long before = test::allocations();
    sched.run_until(3 * hal::kNsPerSec);
    assert_int_equal(test::allocations() - before, 0);
    assert_true(test::allocation_counter_works());
    const std::string status = robot.status_line();
    std::printf("# final status: %s\n", status.c_str());
    assert_true(test::contains(status, "cmd_ok=1 cmd_unsigned=1 cmd_badsig=0 cmd_replayed=1"));
    assert_true(
        test::contains(status, "cmd_empty=0 cmd_junk=0 cmd_junk_bytes=0 cmd_rx=3Hz flood=no"));
    assert_true(test::contains(status, "deadman=1"));
}

}  // namespace

static void test_robot_streams_poses_and_obeys_signed_commands(void**) {
    test::TempDir dir;
    const hal::EurocDataset ds = straight_drive(dir);
    const RobotParams params = robot_params_for(ds);

    hal::LinuxClock wall;
    hal::ReplayClock clock(0);
    hal::ReplayCamera camera(ds, clock);
    hal::ReplayImu imu(ds, clock);
    hal::LoopbackLink net(512);
    Motors motors;
    assert_int_equal(motors.left.init(1000000), 0);
    assert_int_equal(motors.right.init(1000000), 0);
    drivers::DriveParams dp;
    dp.accel_mps2 = 10.0;
    drivers::DifferentialDrive drive(motors.left, motors.right, dp);
    mavlink::SigningKey key;
    for (int i = 0; i < 32; ++i)
        key.secret[i] = static_cast<uint8_t>(i * 5);

    RobotDevices dev;
    dev.camera = &camera;
    dev.imu = &imu;
    Tap tap(net.a());
    dev.udp = &tap;
    dev.drive = &drive;
    dev.key = &key;
    // The robot's UTC clock: 2026-06-15 (signing timestamps are relative to it).
    hal::ManualClock utc(1781481600LL * hal::kNsPerSec);
    const uint64_t now_ts = mavlink::signing_timestamp(1781481600ull * 1000000ull);
    dev.utc = &utc;
    Robot robot(params, clock, wall, dev);
    Scheduler sched(clock);
    robot.add_loops(sched);
    camera.start();
    Station station(net.b());

    sched.run_until(2 * hal::kNsPerSec + 50 * hal::kNsPerMs);
    station.drain();
    check_telemetry_at_2s(station);
    Steps steps{sched, clock};
    check_signed_commands(station, steps, motors, key, now_ts);
    check_no_allocations_to_the_end(tap, sched, robot);
    robot.stop_motors();
}

namespace {

// A camera on the test's clock: small noise frames at `fps`.
class TickCamera final : public hal::Camera {
  public:
    TickCamera(hal::Clock& clock, int fps) : clock_(clock), period_(hal::kNsPerSec / fps) {
        uint32_t x = 12345;
        for (auto& p : pixels_) {
            x = x * 1103515245u + 12345u;
            p = static_cast<uint8_t>(x >> 24);
        }
    }
    int start() override { return 0; }
    int stop() override { return 0; }
    int dequeue(hal::Frame& out, hal::TimeNs timeout) override {
        if (next_ > clock_.now()) {
            if (timeout <= 0) return -EAGAIN;
            clock_.sleep_until(std::min(next_, clock_.now() + timeout));
            if (next_ > clock_.now()) return -EAGAIN;
        }
        out.data = pixels_;
        out.bytes = sizeof pixels_;
        out.width = kW;
        out.height = kH;
        out.stride = kW;
        out.format = hal::PixelFormat::kGrey8;
        out.timestamp = next_;
        out.sequence = seq_++;
        out.buffer_index = 0;
        next_ += period_;
        return 0;
    }
    int requeue(const hal::Frame&) override { return 0; }
    static constexpr int kW = 64, kH = 48;

  private:
    hal::Clock& clock_;
    hal::TimeNs period_, next_ = 0;
    uint32_t seq_ = 0;
    uint8_t pixels_[kW * kH];
};

}  // namespace

// Issue 13.12: the pose stream ran at 16.7 Hz for 20 configured (the next
// pose was due "now + 49 ms", i.e. every third 20 ms tick). Measured on the
// fake clock over 10 s: poses at telemetry_rate_hz, heartbeat and status at 1 Hz.
static void test_stream_rates_hold_to_the_configuration(void**) {
    for (const int rate : {20, 15, 50}) {
        RobotParams params;
        params.pipeline.width = TickCamera::kW;
        params.pipeline.height = TickCamera::kH;
        params.pipeline.use_imu = false;
        params.telemetry.udp_format = StreamFormat::kBoth;
        params.telemetry_rate_hz = rate;
        hal::ManualClock clock(0);
        TickCamera camera(clock, 90);
        hal::LoopbackLink net(4096);
        RobotDevices dev;
        dev.camera = &camera;
        dev.udp = &net.a();
        hal::RealtimeClock utc;
        dev.utc = &utc;
        Robot robot(params, clock, clock, dev);
        Scheduler sched(clock);
        robot.add_loops(sched);
        Station station(net.b());
        // Counted from 1 s to 11 s, draining what arrived every 100 ms.
        sched.run_until(hal::kNsPerSec);
        station.drain();
        const int poses0 = station.pose_lines, beats0 = station.heartbeats;
        const std::string status0 = station.last_status_line;
        int statuses = 0;
        for (int i = 0; i < 100; ++i) {
            sched.run_until(clock.now() + 100 * hal::kNsPerMs);
            const std::string before = station.last_status_line;
            station.drain();
            statuses += station.last_status_line != before;
        }
        const double pose_hz = (station.pose_lines - poses0) / 10.0;
        std::printf("# %d Hz configured: poses %.1f Hz, heartbeats %d, statuses %d in 10 s\n", rate,
                    pose_hz, station.heartbeats - beats0, statuses);
        assert_float_equal(pose_hz, rate, 0.5);
        assert_int_equal(station.odometry, station.pose_lines);
        assert_int_equal(station.heartbeats - beats0, 10);
        assert_int_equal(statuses, 10);
    }
}

static void test_vo_quality_says_why(void**) {
    PipelineStats before, now;
    char line[200];
    format_vo_quality(now, before, line, sizeof line);
    assert_string_equal(line, " vo=ok vo_masked=0");
    before.predicted = 5;
    now = before;
    now.predicted = 8;  // 3 bridged (a lost view or a stall), 1 measured across a stall
    now.after_gap = 1;
    now.light_steps = 14;
    now.masked_cells = 30;
    const size_t n = format_vo_quality(now, before, line, sizeof line);
    assert_string_equal(line, " vo=bridged/3,stall/1,light_step/14 vo_masked=30");
    assert_int_equal(n, std::strlen(line));
    format_vo_quality(now, before, line, 12);  // cut, still terminated
    assert_int_equal(std::strlen(line), 11);
}

static void test_pose_line_format(void**) {
    fusion::PoseSample p;
    p.t = 12345678901;
    p.x = 0.1234567;
    p.y = -0.5;
    p.yaw = M_PI / 2;
    p.qw = std::cos(M_PI / 4);
    p.qz = std::sin(M_PI / 4);
    char line[160];
    const size_t n = format_pose_line(p, 87, line, sizeof line);
    assert_string_equal(line, "P 12.345679 0.123457 -0.500000 0.000000 0.000 0.000 90.000 87\n");
    assert_int_equal(n, std::strlen(line));
}

namespace {

// A serial port that takes at most `room` bytes per write.
class SlowPort final : public hal::ByteStream {
  public:
    ssize_t read(uint8_t*, size_t) override { return 0; }
    ssize_t write(const uint8_t* buf, size_t len) override {
        const size_t n = std::min(len, room);
        out.append(reinterpret_cast<const char*>(buf), n);
        return static_cast<ssize_t>(n);
    }
    size_t room = 0;
    std::string out;
};

}  // namespace

static void test_serial_telemetry_never_splits_a_message(void**) {
    SlowPort port;
    TelemetryParams tp;
    tp.serial_format = StreamFormat::kText;
    Telemetry tel(tp, nullptr, &port);
    fusion::PoseSample p;
    p.valid_increment = true;
    p.inliers = 32;
    // The port is stuck: 8 KiB of lines are buffered, later ones dropped whole.
    for (int i = 0; i < 400; ++i) {
        p.t = i * 11 * hal::kNsPerMs;
        p.x = 0.001 * i;
        tel.pose(p);
        tel.flush();
    }
    assert_int_equal(port.out.size(), 0);
    const TelemetryStats s = tel.stats();
    assert_true(s.serial_dropped > 0);
    assert_int_equal(s.poses, 400);
    // Then it drains, 100 bytes per write, and every line arrives whole.
    port.room = 100;
    for (int i = 0; i < 200; ++i)
        tel.flush();
    assert_true(port.out.size() > 7000);
    assert_int_equal(port.out.back(), '\n');
    size_t lines = 0, pos = 0;
    while (pos < port.out.size()) {
        const size_t nl = port.out.find('\n', pos);
        assert_true(nl != std::string::npos);
        const std::string line = port.out.substr(pos, nl - pos);
        assert_true(line.rfind("P ", 0) == 0);
        double f[7];
        int q;
        assert_int_equal(std::sscanf(line.c_str(), "P %lf %lf %lf %lf %lf %lf %lf %d", &f[0], &f[1],
                                     &f[2], &f[3], &f[4], &f[5], &f[6], &q),
                         8);
        assert_int_equal(q, 50);
        ++lines;
        pos = nl + 1;
    }
    assert_int_equal(lines + tel.stats().serial_dropped, 400);
    assert_int_equal(tel.stats().serial_bytes, port.out.size());
}

static void test_scheduler_keys_reach_the_loops(void**) {
    Config cfg;
    std::vector<ConfigError> errors;
    assert_true(
        load_config_string("[scheduler]\nimu_rate_hz = 200\nintegrator_period_ms = 50\n"
                           "imu_priority = 90\nframe_priority = 60\nimu_cpu = 1\n"
                           "telemetry_rate_hz = 10\n[telemetry]\nsystem_id = 7\n",
                           "test", cfg, errors));
    const RobotParams rp = robot_params(cfg, camera_from_config(cfg), 640, 480);
    assert_int_equal(rp.telemetry.sysid, 7);
    assert_int_equal(rp.telemetry_rate_hz, 10);
    struct NoCamera final : hal::Camera {
        int start() override { return 0; }
        int stop() override { return 0; }
        int dequeue(hal::Frame&, hal::TimeNs) override { return -EAGAIN; }
        int requeue(const hal::Frame&) override { return 0; }
    } cam;
    hal::ReplayClock clock(0);
    RobotDevices dev;
    dev.camera = &cam;
    Robot robot(rp, clock, clock, dev);
    Scheduler sched(clock);
    robot.add_loops(sched);
    const auto& loops = sched.loops();
    assert_int_equal(loops.size(), 4);  // imu, frame, integrator, link
    assert_string_equal(loops[0]->spec().name, "imu");
    assert_int_equal(loops[0]->spec().period, 5 * hal::kNsPerMs);
    assert_int_equal(loops[0]->spec().fifo_priority, 90);
    assert_int_equal(loops[0]->spec().cpu, 1);
    assert_int_equal(loops[1]->spec().fifo_priority, 60);
    assert_int_equal(loops[2]->spec().period, 50 * hal::kNsPerMs);
    assert_int_equal(loops[2]->spec().fifo_priority, 75);  // the default
    assert_string_equal(loops[3]->spec().name, "link");
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_robot_streams_poses_and_obeys_signed_commands),
        cmocka_unit_test(test_stream_rates_hold_to_the_configuration),
        cmocka_unit_test(test_vo_quality_says_why),
        cmocka_unit_test(test_pose_line_format),
        cmocka_unit_test(test_serial_telemetry_never_splits_a_message),
        cmocka_unit_test(test_scheduler_keys_reach_the_loops),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
