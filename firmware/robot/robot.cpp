#include "firmware/robot/robot.h"

#include <algorithm>
#include <cassert>
#include <cstdio>
#include <cstring>

#include "base/log.h"

namespace suelo {
namespace {

PipelineParams without_output_loop(PipelineParams p) {
    p.output_loop = false;  // the link loop drains the poses
    return p;
}

// snprintf that appends and never overruns.
struct Appender {
    char* out;
    size_t cap;
    size_t len = 0;
    template <typename... A>
    void operator()(const char* fmt, A... a) {
        if (len + 1 >= cap) return;
        const int n = std::snprintf(out + len, cap - len, fmt, a...);
        if (n > 0) len = std::min(cap - 1, len + static_cast<size_t>(n));
    }
};

const char* chip_state(const drivers::SensorHealth& h) {
    return h.healthy() ? "ok" : drivers::sensor_state_name(h.state);
}

uint64_t chip_faults(const drivers::SensorHealth& h) {
    // The first reset is the power-on one, not a fault.
    return h.bus_errors + (h.resets > 0 ? h.resets - 1 : 0) + h.config_mismatches +
           h.configure_failures + h.identity_failures + h.stuck;
}

}  // namespace

Robot::Robot(const RobotParams& params, hal::Clock& clock, hal::Clock& wall,
             const RobotDevices& dev, PoseSink* extra_sink)
    : params_(params),
      clock_(clock),
      dev_(dev),
      extra_sink_(extra_sink),
      pipeline_(without_output_loop(params.pipeline), clock, wall, *dev.camera, dev.imu, sink_),
      telemetry_(params.telemetry, dev.udp, dev.serial) {
    assert(!dev_.udp || dev_.utc);  // the command link's window needs the UTC clock
    if (dev_.udp)
        commands_.emplace(*dev_.udp, dev_.key, params.telemetry.sysid, params.max_speed_mps,
                          params.max_turn_rate_rps, *dev_.utc);
    for (drivers::SoftPwm* p : dev_.soft_pwms)
        pwm_tasks_.push_back(std::make_unique<SoftPwmTask>(*p, clock));
}

void Robot::add_loops(Scheduler& sched) {
    sched_ = &sched;
    pipeline_.add_loops(sched);
    LoopSpec link;
    link.name = "link";
    link.period = 20 * hal::kNsPerMs;  // 50 Hz: commands, drive ramps, telemetry
    link.fifo_priority = params_.link_priority;
    sched.add(link, link_task_);
    if (commands_) {
        LoopSpec rx;
        rx.name = "cmdrx";
        rx.kind = LoopKind::kEvent;
        rx.period = 100 * hal::kNsPerMs;  // the station's 10 Hz; waits up to 5 periods
        rx.fifo_priority = params_.link_priority;
        sched.add(rx, receive_task_);
    }
    for (auto& t : pwm_tasks_) {
        LoopSpec s;
        s.name = "softpwm";
        s.kind = LoopKind::kEvent;
        s.period = 10 * hal::kNsPerMs;
        s.fifo_priority = std::min(99, params_.pipeline.loops.imu_priority + 5);
        sched.add(s, *t);
    }
}

void Robot::Sink::write(const fusion::PoseSample& p) {
    r_.latest_ = p;
    r_.have_latest_ = true;
    r_.latest_sent_ = false;
    if (r_.extra_sink_) r_.extra_sink_->write(p);
}

bool Robot::LinkTask::run(hal::TimeNs now) {
    Robot& r = r_;
    if (r.started_ < 0) {
        r.started_ = now;
        r.next_status_ = now + hal::kNsPerSec;
        r.last_status_t_ = now;
    }
    drivers::DriveCommand cmd;
    if (r.commands_ && r.commands_->take(cmd) && r.dev_.drive) {
        r.dev_.drive->command(cmd, now);
        r.last_station_command_ = now;
    }
    r.pipeline_.flush();  // -> Sink::write: the newest estimate
    if (r.dev_.follower && r.dev_.drive && r.have_latest_ &&
        now - r.last_station_command_ > hal::kNsPerSec) {
        const CalibrationState c =
            r.pipeline_.calibration();  // not the whole stats, 50 times a second
        // In a camera outage the position is not measured (gyro-only
        // poses hold it): the route is not driven blind, the robot waits.
        if (r.latest_.flags & fusion::kPoseGyroOnly) {
            r.dev_.drive->command(drivers::DriveCommand{}, now);
        } else if (c == CalibrationState::kDone || c == CalibrationState::kNoImu) {
            r.dev_.drive->command(r.dev_.follower->update(r.latest_), now);
            if (r.dev_.follower->done()) r.route_done_.store(true);
        }
    }
    if (r.dev_.drive) {
        const int e = r.dev_.drive->update(now);
        if (e < 0) LOG_WARN_RL("motors", "motor write failed: %s", std::strerror(-e));
    }
    if (r.have_latest_ && !r.latest_sent_ && now >= r.next_pose_) {
        r.telemetry_.pose(r.latest_);
        r.latest_sent_ = true;
        // Absolute deadlines: on 20 ms ticks, 20 Hz goes out at 0, 60, 100,
        // 160, 200 ms..., 20 a second ("now + period" made it 60 ms: 16.7 Hz).
        const hal::TimeNs period = hal::kNsPerSec / std::max(1, r.params_.telemetry_rate_hz);
        r.next_pose_ += period;
        if (r.next_pose_ <= now) r.next_pose_ = now + period;  // after a gap: no burst
    }
    if (now >= r.next_status_) {
        r.next_status_ += hal::kNsPerSec;
        if (r.next_status_ <= now) r.next_status_ = now + hal::kNsPerSec;
        const bool camera_ok = !r.dev_.watchdog || r.dev_.watchdog->health().healthy;
        r.telemetry_.heartbeat(camera_ok);
        char line[900];
        r.format_status(line, sizeof line, true);
        r.telemetry_.status(line, camera_ok ? mavlink::kSeverityInfo : mavlink::kSeverityWarning);
    }
    r.telemetry_.flush();
    return true;
}

bool Robot::ReceiveTask::run(hal::TimeNs wait) {
    // On the inline scheduler (wait 0) this drains between the other loops'
    // steps; on threads it sleeps in poll() until a datagram arrives.
    int n = r_.commands_->receive(r_.clock_.now());
    if (n == 0 && wait > 0 && r_.dev_.udp->wait(wait) > 0)
        n = r_.commands_->receive(r_.clock_.now());
    return n > 0;
}

bool Robot::SoftPwmTask::run(hal::TimeNs wait) {
    const hal::TimeNs now = clock.now();
    const hal::TimeNs next = pwm.step(now);
    clock.sleep_until(std::min(next, now + wait));
    return true;
}

void Robot::stop_motors() {
    if (dev_.drive) dev_.drive->stop();
}

void Robot::flush() {
    pipeline_.flush();
}

std::string Robot::status_line() const {
    char line[900];
    format_status(line, sizeof line, false);
    return line;
}

namespace {}  // namespace

// vo=ok, or why the estimate degraded since `before` (the last status, or
// the start): the frames lost, bridged by the motion model (a stall, a lost
// view), measured across a stall, on low texture or across a light step,
// with their counts.
size_t format_vo_quality(const PipelineStats& now, const PipelineStats& before, char* out,
                         size_t cap) {
    Appender a{out, cap};
    const struct {
        const char* name;
        uint64_t n;
    } why[] = {
        {"lost", now.invalid_motion - before.invalid_motion},
        {"bridged", now.predicted - before.predicted},  // the motion model stood in
        {"stall", now.after_gap - before.after_gap},    // measured across a gap
        {"low_texture", now.low_texture - before.low_texture},
        {"light_step", now.light_steps - before.light_steps},
        {"gyro_only", now.gyro_only_poses - before.gyro_only_poses},  // a camera outage
    };
    const char* sep = " vo=";
    for (const auto& w : why) {
        if (w.n == 0) continue;
        a("%s%s/%llu", sep, w.name, static_cast<unsigned long long>(w.n));
        sep = ",";
    }
    if (*sep == ' ') a(" vo=ok");
    a(" vo_masked=%d", now.masked_cells);
    return a.len;
}

namespace {

void append_frames(Appender& a, const PipelineStats& p) {
    a(" frames=%llu skipped=%llu decode_fail=%llu invalid=%llu predicted=%llu calib=%s",
      static_cast<unsigned long long>(p.frames), static_cast<unsigned long long>(p.skipped),
      static_cast<unsigned long long>(p.decode_failures),
      static_cast<unsigned long long>(p.invalid_motion),
      static_cast<unsigned long long>(p.predicted), calibration_state_name(p.calibration));
}

void append_camera(Appender& a, const RobotDevices& dev) {
    if (dev.watchdog) {
        const drivers::CameraHealth h = dev.watchdog->health();
        a(" cam=%s cam_timeouts=%llu cam_lost=%llu cam_reopens=%llu", h.healthy ? "ok" : "down",
          static_cast<unsigned long long>(h.timeouts),
          static_cast<unsigned long long>(h.device_errors),
          static_cast<unsigned long long>(h.reopens));
    }
    if (dev.capture) {
        const hal::CaptureStats v = dev.capture->stats();
        a(" cam_drops=%llu cam_bad=%llu cam_io=%llu cam_restamped=%llu",
          static_cast<unsigned long long>(v.dropped),
          static_cast<unsigned long long>(v.error_buffers),
          static_cast<unsigned long long>(v.io_errors),
          static_cast<unsigned long long>(v.restamped));
    }
}

void append_imu(Appender& a, const PipelineStats& p, const RobotDevices& dev) {
    a(" imu_samples=%llu imu_dropped=%llu mag_used=%llu mag_disturbed=%llu",
      static_cast<unsigned long long>(p.imu_samples),
      static_cast<unsigned long long>(p.imu_dropped), static_cast<unsigned long long>(p.mag_used),
      static_cast<unsigned long long>(p.mag_rejected));
    if (!dev.chips) return;
    const drivers::ChipImuSource::Health h = dev.chips->health();
    a(" gyro=%s/%llu accel=%s/%llu mag=%s/%llu", chip_state(h.gyro),
      static_cast<unsigned long long>(chip_faults(h.gyro)), chip_state(h.accel),
      static_cast<unsigned long long>(chip_faults(h.accel)), chip_state(h.mag),
      static_cast<unsigned long long>(chip_faults(h.mag)));
}

void append_commands(Appender& a, const CommandLink& commands) {
    const CommandStats c = commands.stats();
    using ull = unsigned long long;
    a(" cmd=%s cmd_ok=%llu cmd_unsigned=%llu cmd_badsig=%llu cmd_replayed=%llu "
      "cmd_future=%llu cmd_malformed=%llu",
      commands.enabled() ? "signed" : "disabled", static_cast<ull>(c.accepted),
      static_cast<ull>(c.unsigned_rejected), static_cast<ull>(c.bad_signature),
      static_cast<ull>(c.replayed), static_cast<ull>(c.future),
      static_cast<ull>(c.malformed + c.wrong_target));
    a(" cmd_empty=%llu cmd_junk=%llu cmd_junk_bytes=%llu cmd_rx=%lluHz flood=%s",
      static_cast<ull>(c.empty), static_cast<ull>(c.junk), static_cast<ull>(c.junk_bytes),
      static_cast<ull>(c.rate), c.flood ? "yes" : "no");
}

void append_drive(Appender& a, const RobotDevices& dev, const TelemetryStats& t) {
    if (dev.drive) {
        const drivers::DriveStatus s = dev.drive->status();
        a(" v=%.3f w=%.3f deadman=%llu motor_faults=%llu", s.current.v, s.current.omega,
          static_cast<unsigned long long>(s.deadman_stops),
          static_cast<unsigned long long>(s.motor_faults));
    }
    a(" tx_dropped=%llu", static_cast<unsigned long long>(t.udp_dropped + t.serial_dropped));
}

}  // namespace

// Loop rates over the last status period (live) or since the start; jitter
// p99, overruns, misses since the start.
size_t Robot::format_loops(char* out, size_t cap, hal::TimeNs now, bool live) const {
    Appender a{out, cap};
    const hal::TimeNs since = live ? last_status_t_ : std::max<hal::TimeNs>(0, started_.load());
    const double dt = 1e-9 * static_cast<double>(std::max<hal::TimeNs>(1, now - since));
    const auto& loops = sched_->loops();
    for (size_t i = 0; i < loops.size() && i < 16; ++i) {
        const LoopSpec& spec = loops[i]->spec();
        if (std::strcmp(spec.name, "softpwm") == 0) continue;
        const LoopSummary s = loops[i]->stats().summary();
        a(" %s=%.1fHz/p99=%lldus/ovr=%llu/miss=%llu", spec.name,
          static_cast<double>(s.activations - (live ? last_activations_[i] : 0)) / dt,
          static_cast<long long>(s.jitter_p99 / 1000), static_cast<unsigned long long>(s.overruns),
          static_cast<unsigned long long>(s.missed_deadlines));
        if (live) last_activations_[i] = s.activations;
    }
    if (live) last_status_t_ = now;
    return a.len;
}

size_t Robot::format_status(char* out, size_t cap, bool live) const {
    Appender a{out, cap};
    const hal::TimeNs now = clock_.now();
    a("t=%.3f", 1e-9 * static_cast<double>(now));
    if (sched_) a.len += format_loops(out + a.len, cap - a.len, now, live);
    const PipelineStats p = pipeline_.stats();
    a.len += format_vo_quality(p, live ? last_vo_ : PipelineStats{}, out + a.len, cap - a.len);
    if (live) last_vo_ = p;
    append_frames(a, p);
    append_camera(a, dev_);
    append_imu(a, p, dev_);
    if (commands_) append_commands(a, *commands_);
    append_drive(a, dev_, telemetry_.stats());
    return a.len;
}

}  // namespace suelo
