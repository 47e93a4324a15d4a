#include "app/run_robot.h"

#include <signal.h>
#include <time.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <thread>

#include "app/robot_devices.h"
#include "base/durable_file.h"
#include "base/log.h"
#include "base/ring.h"
#include "dataset/recorder.h"
#include "drivers/camera_watchdog.h"
#include "drivers/differential_drive.h"
#include "drivers/l298n.h"
#include "drivers/soft_pwm.h"
#include "firmware/config/camera_config.h"
#include "firmware/robot/pipeline_config.h"
#include "firmware/robot/robot.h"
#include "hal/linux/clock_linux.h"
#include "hal/linux/gpio_gpiod.h"
#include "hal/linux/i2c_linux.h"
#include "hal/linux/pwm_sysfs.h"
#include "hal/linux/serial_termios.h"
#include "hal/linux/stop_signals.h"
#include "hal/linux/udp_socket.h"
#include "hal/linux/v4l2_camera.h"

namespace suelo {
namespace {

constexpr int kFailure = 1;

// Writes every pose as a TUM line from its own thread: the link loop only
// pushes into a ring (a full ring drops and counts), file I/O never blocks it.
// The file is durable (base/durable_file.h): written beside --trajectory and
// renamed over it by finish(); destroyed unfinished (a start-up failure),
// the writer is stopped and the old file left as it was.
class TumFile final : public PoseSink {
  public:
    TumFile() = default;
    ~TumFile() override { close(); }
    // No path: nothing is written. 0, or -1 (reported).
    int open(const char* path) {
        if (!path) return 0;
        std::string error;
        if (!file_.open(path, error)) {
            std::fprintf(stderr, "suelo run: %s\n", error.c_str());
            return -1;
        }
        std::fprintf(file_.stream(), "# suelo run\n# t x y z qx qy qz qw\n");
        thread_ = std::thread([this] { loop(); });
        return 0;
    }
    bool active() const { return file_.stream() != nullptr; }
    void write(const fusion::PoseSample& p) override {
        if (!(p.flags & fusion::kPoseGyroOnly)) ring_.push(p);  // a frame's pose each
    }
    // Drains the ring and stops the writer. The number of poses dropped.
    uint64_t close() {
        if (thread_.joinable()) {
            running_.store(false);
            thread_.join();
        }
        return ring_.dropped();
    }
    // close(), then the file renamed into place; 0, or -1 (reported).
    int finish(const char* path) {
        if (const uint64_t lost = close(); lost > 0)
            std::fprintf(stderr, "suelo run: %s: %llu poses dropped (the writer fell behind)\n",
                         path, static_cast<unsigned long long>(lost));
        std::string error;
        if (!active() || file_.commit(error)) return 0;
        std::fprintf(stderr, "suelo run: %s\n", error.c_str());
        return -1;
    }

  private:
    void loop() {
        fusion::PoseSample p;
        for (;;) {
            const bool more = running_.load();
            while (ring_.pop(p))
                write_tum_line(file_.stream(), p);
            if (!more) break;
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
    }
    DurableFile file_;
    SpscRing<fusion::PoseSample, 4096> ring_;
    std::atomic<bool> running_{true};
    std::thread thread_;
};

// The motor hardware: four direction lines and two enables.
struct MotorHardware {
    hal::GpiodOutput in[4];
    hal::GpiodOutput en_line[2];  // software PWM
    std::unique_ptr<hal::SysfsPwm> sysfs[2];
    std::unique_ptr<drivers::SoftPwm> soft[2];
    std::unique_ptr<drivers::L298nMotor> left, right;
    std::unique_ptr<drivers::DifferentialDrive> drive;
};

int open_motors(const Config& cfg, hal::Sys& sys, hal::Clock& clock, MotorHardware& m) {
    const auto& c = cfg.motors;
    const int lines[4] = {c.in1_line, c.in2_line, c.in3_line, c.in4_line};
    for (int i = 0; i < 4; ++i) {
        const int r = m.in[i].open(c.gpio_chip, static_cast<unsigned>(lines[i]), false, "suelo");
        if (r < 0) {
            std::fprintf(stderr, "suelo run: motors.in%d_line: %s line %d: %s\n", i + 1,
                         c.gpio_chip.c_str(), lines[i], std::strerror(-r));
            return r;
        }
    }
    hal::Pwm* en[2];
    if (c.pwm == "software") {
        const int en_lines[2] = {c.ena_line, c.enb_line};
        for (int i = 0; i < 2; ++i) {
            const int r =
                m.en_line[i].open(c.gpio_chip, static_cast<unsigned>(en_lines[i]), false, "suelo");
            if (r < 0) {
                std::fprintf(stderr, "suelo run: motors.en%c_line: %s line %d: %s\n", "ab"[i],
                             c.gpio_chip.c_str(), en_lines[i], std::strerror(-r));
                return r;
            }
            m.soft[i] = std::make_unique<drivers::SoftPwm>(m.en_line[i]);
            en[i] = m.soft[i].get();
        }
    } else {
        const int ch[2] = {c.ena_channel, c.enb_channel};
        for (int i = 0; i < 2; ++i) {
            m.sysfs[i] =
                std::make_unique<hal::SysfsPwm>(sys, clock, "/sys/class/pwm", c.pwm_chip, ch[i]);
            const int r = m.sysfs[i]->open();
            if (r < 0) {
                std::fprintf(stderr, "suelo run: motors.en%c_channel: pwmchip%d/pwm%d: %s\n",
                             "ab"[i], c.pwm_chip, ch[i], std::strerror(-r));
                return r;
            }
            en[i] = m.sysfs[i].get();
        }
    }
    m.left = std::make_unique<drivers::L298nMotor>(m.in[0], m.in[1], *en[0], c.invert_left);
    m.right = std::make_unique<drivers::L298nMotor>(m.in[2], m.in[3], *en[1], c.invert_right);
    const uint32_t period = static_cast<uint32_t>(1000000000LL / c.pwm_frequency_hz);
    int r = m.left->init(period);
    if (r == 0) r = m.right->init(period);
    if (r < 0) {
        std::fprintf(stderr, "suelo run: motors: setting up the PWM failed: %s\n",
                     std::strerror(-r));
        return r;
    }
    const drivers::DriveParams p = drive_params(cfg);
    m.drive = std::make_unique<drivers::DifferentialDrive>(*m.left, *m.right, p);
    return 0;
}

int motors_off_now(MotorHardware& m) {
    int r = m.left->stop();
    const int r2 = m.right->stop();
    return r < 0 ? r : r2;
}

// The robot's devices on their Linux backends, opened in the order their
// failures are reported: the IMU bus, the telemetry links, the motors (the
// camera opens at start()).
struct RobotHardware {
    RobotHardware(const Config& cfg, hal::Sys& sys, hal::Clock& clock)
        : bus(sys, cfg.imu.i2c_bus),
          imu(bus, clock, cfg),
          v4l2(sys, v4l2_settings(cfg), clock),
          camera(v4l2, clock, watchdog_params(cfg)) {}
    static hal::V4l2Settings v4l2_settings(const Config& cfg) {
        hal::V4l2Settings vs;
        vs.device = cfg.camera.device;
        vs.width = cfg.camera.width;
        vs.height = cfg.camera.height;
        vs.fps = cfg.camera.fps;
        vs.auto_exposure = cfg.camera.auto_exposure;
        vs.exposure_us = cfg.camera.exposure_us;
        vs.gain = cfg.camera.gain;
        vs.buffers = cfg.camera.buffers;
        return vs;
    }
    static drivers::WatchdogParams watchdog_params(const Config& cfg) {
        drivers::WatchdogParams wp;
        wp.timeout = static_cast<hal::TimeNs>(cfg.camera.watchdog_ms) * hal::kNsPerMs;
        return wp;
    }

    hal::LinuxI2cBus bus;
    ImuChips imu;
    hal::V4l2Camera v4l2;
    drivers::CameraWatchdog camera;
    std::unique_ptr<hal::UdpSocket> udp;
    std::unique_ptr<hal::TermiosSerial> serial;
    MotorHardware motors;
};

int open_hardware(const Config& cfg, hal::Sys& sys, hal::Clock& clock, RobotHardware& hw) {
    if (const int r = hw.bus.open(); r < 0) {
        std::fprintf(stderr, "suelo run: imu.i2c_bus: %s: %s\n", cfg.imu.i2c_bus.c_str(),
                     std::strerror(-r));
        return r;
    }
    std::string error;
    if (const int r = open_telemetry_socket(cfg, sys, hw.udp, error); r < 0) {
        std::fprintf(stderr, "suelo run: %s\n", error.c_str());
        return r;
    }
    if (!cfg.telemetry.serial_port.empty()) {
        hw.serial = std::make_unique<hal::TermiosSerial>(
            sys, cfg.telemetry.serial_port, static_cast<unsigned>(cfg.telemetry.serial_baud));
        if (const int r = hw.serial->open(); r < 0) {
            std::fprintf(stderr, "suelo run: telemetry.serial_port: %s: %s\n",
                         cfg.telemetry.serial_port.c_str(), std::strerror(-r));
            return r;
        }
    }
    if (cfg.motors.enabled) return open_motors(cfg, sys, clock, hw.motors);
    return 0;
}

RobotDevices robot_devices(RobotHardware& hw, Recorder* recorder, const mavlink::SigningKey* key,
                           const hal::Clock& utc) {
    RobotDevices dev;
    dev.camera = recorder ? &recorder->camera(hw.camera) : static_cast<hal::Camera*>(&hw.camera);
    dev.imu =
        recorder ? &recorder->imu(hw.imu.source) : static_cast<hal::ImuSource*>(&hw.imu.source);
    dev.udp = hw.udp.get();
    dev.serial = hw.serial.get();
    dev.drive = hw.motors.drive.get();
    dev.key = key;
    dev.utc = &utc;
    for (auto& s : hw.motors.soft)
        if (s) dev.soft_pwms.push_back(s.get());
    dev.watchdog = &hw.camera;
    dev.capture = &hw.v4l2;
    dev.chips = &hw.imu.source;
    return dev;
}

// Runs until a stop signal or --duration, the status on stderr every 10 s.
void wait_for_stop(hal::StopSignals& stop_signals, const RunOptions& opt, hal::Clock& clock,
                   const Robot& robot) {
    const hal::TimeNs t0 = clock.now();
    hal::TimeNs next_print = t0 + 10 * hal::kNsPerSec;
    int sig = 0;
    for (;;) {
        sig = stop_signals.wait_for(200 * hal::kNsPerMs);
        if (sig > 0) break;
        const hal::TimeNs now = clock.now();
        if (opt.duration_s > 0 && now - t0 >= static_cast<hal::TimeNs>(opt.duration_s * 1e9)) break;
        if (now >= next_print) {
            next_print += 10 * hal::kNsPerSec;
            std::fprintf(stderr, "suelo run: %s\n", robot.status_line().c_str());
        }
    }
    if (sig > 0) LOG_INFO("run", "%s: stopping", strsignal(sig));
}

// The recording's counts; 0, or -1 when it stopped on a failed write.
int close_recorder(Recorder& recorder, const char* dir) {
    const int r = recorder.close();
    const RecorderStats rs = recorder.stats();
    std::fprintf(
        stderr,
        "suelo record: %s: %llu frames (%llu dropped), %llu IMU samples (%llu "
        "dropped), %llu magnetometer samples (%llu dropped), %llu write errors\n",
        dir, static_cast<unsigned long long>(rs.frames),
        static_cast<unsigned long long>(rs.frames_dropped), static_cast<unsigned long long>(rs.imu),
        static_cast<unsigned long long>(rs.imu_dropped), static_cast<unsigned long long>(rs.mag),
        static_cast<unsigned long long>(rs.mag_dropped),
        static_cast<unsigned long long>(rs.write_errors));
    return r < 0 ? -1 : 0;
}

void print_run_map(const MapWorker& map, const PipelineStats& st) {
    print_map_summary(map_summary(map, st, 0, 0), stderr);
}

// The camera, then the loops on their threads. 0, or -1 (printed, the
// motors stopped).
int start_loops(const Config& cfg, RobotHardware& hw, Robot& robot, Scheduler& sched) {
    if (const int r = hw.camera.start(); r < 0) {
        std::fprintf(stderr, "suelo run: camera.device: %s\n", hw.camera.last_error());
        robot.stop_motors();
        return -1;
    }
    robot.add_loops(sched);
    if (const int r = sched.start(cfg.scheduler.lock_memory); r < 0) {
        std::fprintf(stderr, "suelo run: cannot start the loops: %s\n", std::strerror(-r));
        robot.stop_motors();
        hw.camera.stop();
        return -1;
    }
    return 0;
}

// The loops stopped, then the motors (before their lines are released) and
// the camera; the status and loop summary printed; the map, the recording
// and the trajectory closed. 0, or kFailure when one of them failed.
int stop_robot(const RunOptions& opt, Scheduler& sched, Robot& robot, RobotHardware& hw,
               MapWorker* map, Recorder* recorder, TumFile& tum_sink) {
    sched.stop();
    robot.stop_motors();
    robot.flush();
    hw.camera.stop();
    std::fprintf(stderr, "suelo run: %s\n", robot.status_line().c_str());
    sched.print_summary(stderr);
    int rc = 0;
    if (map && close_map(*map, opt.map, "suelo run") != 0) rc = kFailure;
    if (map) print_run_map(*map, robot.pipeline().stats());
    if (recorder && close_recorder(*recorder, opt.record) < 0) rc = kFailure;
    if (tum_sink.finish(opt.trajectory) < 0) return kFailure;
    return rc;
}

}  // namespace

int run_robot(const Config& cfg, const RunOptions& opt) {
    // Taken synchronously by this thread (wait_for_stop), blocked before any
    // thread starts.
    hal::StopSignals stop_signals;

    hal::Sys& sys = hal::linux_sys();
    hal::LinuxClock clock;
    hal::RealtimeClock utc;

    // Drive-command key first: a bad key file is a configuration error.
    mavlink::SigningKey key;
    bool have_key = false;
    if (load_drive_key(cfg, "suelo run", key, have_key) < 0) return kFailure;
    if (!have_key && cfg.motors.enabled)
        LOG_WARN("run", "no telemetry.signing_key_file: drive commands will be refused");

    RobotHardware hw(cfg, sys, clock);
    if (open_hardware(cfg, sys, clock, hw) < 0) return kFailure;
    // Every return below stops the trajectory's writer (its destructor).
    TumFile tum_sink;
    if (tum_sink.open(opt.trajectory) < 0) return kFailure;
    std::unique_ptr<Recorder> recorder;
    if (opt.record &&
        !(recorder = open_recorder(cfg, opt.record, /*lossless=*/false, "suelo record: --out")))
        return kFailure;

    const RobotParams rp =
        robot_params(cfg, camera_from_config(cfg), cfg.camera.width, cfg.camera.height);
    const RobotDevices dev = robot_devices(hw, recorder.get(), have_key ? &key : nullptr, utc);
    Robot robot(rp, clock, clock, dev, tum_sink.active() ? &tum_sink : nullptr);
    std::unique_ptr<MapWorker> map;  // on its own thread, below the loops
    if (opt.map.wanted()) {
        if (!(map = open_map(opt.map, cfg, rp.pipeline, /*threaded=*/true, "suelo run")))
            return kFailure;
        robot.set_map(map.get());
        map->start();
    }

    Scheduler sched(clock);
    if (start_loops(cfg, hw, robot, sched) < 0) return kFailure;
    LOG_INFO("run", "running; SIGINT or SIGTERM stops (status every 10 s on stderr)");
    wait_for_stop(stop_signals, opt, clock, robot);
    return stop_robot(opt, sched, robot, hw, map.get(), recorder.get(), tum_sink);
}

int motors_off(const Config& cfg) {
    if (!cfg.motors.enabled) {
        std::fprintf(stderr, "suelo motors-off: motors.enabled is false: nothing to do\n");
        return 0;
    }
    hal::LinuxClock clock;
    MotorHardware motors;
    if (open_motors(cfg, hal::linux_sys(), clock, motors) < 0) return kFailure;
    if (const int r = motors_off_now(motors); r < 0) {
        std::fprintf(stderr, "suelo motors-off: %s\n", std::strerror(-r));
        return kFailure;
    }
    std::printf("motors off\n");
    return 0;
}

}  // namespace suelo
