// The whole robot firmware on whatever devices it is given: the odometry
// pipeline (IMU, frame and integrator loops) plus the link loop (50 Hz):
//   drive commands in (signed MANUAL_CONTROL) -> differential drive (+deadman)
//   poses -> telemetry at telemetry_rate_hz, HEARTBEAT and status at 1 Hz
// and one event loop per software-PWM line. `suelo run` builds the devices
// with the Linux backends (firmware/run_robot.cpp), `suelo sim` with the
// simulator's, tests with fakes. Every device but the camera is optional.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "base/ring.h"
#include "drivers/camera_watchdog.h"
#include "drivers/chip_imu_source.h"
#include "drivers/differential_drive.h"
#include "drivers/soft_pwm.h"
#include "firmware/link/command_link.h"
#include "firmware/link/telemetry.h"
#include "firmware/pipeline/pipeline.h"
#include "firmware/robot/route_follower.h"
#include "firmware/runtime/scheduler.h"

namespace suelo {

struct RobotDevices {
    hal::Camera* camera = nullptr;  // required (wrapped in the watchdog when there is one)
    hal::ImuSource* imu = nullptr;
    hal::Datagram* udp = nullptr;  // telemetry out, commands in
    hal::ByteStream* serial = nullptr;
    drivers::DifferentialDrive* drive = nullptr;
    const mavlink::SigningKey* key = nullptr;  // null: drive commands disabled
    // The robot's UTC clock (ns since 1970) for the command timestamps'
    // window (CommandPolicy); required with udp (hal::RealtimeClock on the
    // robot and in the simulator).
    const hal::Clock* utc = nullptr;
    std::vector<drivers::SoftPwm*> soft_pwms;
    // Drives a route on the pose estimate once the IMU is calibrated; a
    // station command takes over for the deadman time.
    RouteFollower* follower = nullptr;
    // For the status message only.
    const drivers::CameraWatchdog* watchdog = nullptr;
    const hal::CaptureCounters* capture = nullptr;
    const drivers::ChipImuSource* chips = nullptr;
};

struct RobotParams {
    PipelineParams pipeline;
    TelemetryParams telemetry;
    int telemetry_rate_hz = 20;
    double max_speed_mps = 0.15;  // full MANUAL_CONTROL deflection
    double max_turn_rate_rps = 1.57;
    // The link loop carries the drive's deadman: real-time like the others.
    int link_priority = 60;
};

// " vo=ok" or " vo=lost/N,bridged/N,stall/N,low_texture/N,light_step/N" (what
// degraded the estimate between the two counters' readings), then
// " vo_masked=N"; the status line's part. Returns the length written.
size_t format_vo_quality(const PipelineStats& now, const PipelineStats& before, char* out,
                         size_t cap);

class Robot {
  public:
    Robot(const RobotParams& params, hal::Clock& clock, hal::Clock& wall, const RobotDevices& dev,
          PoseSink* extra_sink = nullptr);

    // Feeds the floor map (before the loops start; firmware/mapping).
    void set_map(MapSink* map) { pipeline_.set_map(map); }
    // Adds every loop to the scheduler (before it starts).
    void add_loops(Scheduler& sched);
    // Motors off now (exit, signal, fatal error). Safe to call repeatedly.
    void stop_motors();
    // The status line as sent at 1 Hz ("t=... key=value ..."), from any
    // thread; loop rates here are averages since the start.
    std::string status_line() const;
    bool finished() const { return pipeline_.finished(); }
    // The route is driven (false without a follower).
    bool route_done() const { return route_done_.load(); }
    Pipeline& pipeline() { return pipeline_; }
    const Telemetry& telemetry() const { return telemetry_; }
    CommandLink* commands() { return commands_ ? &*commands_ : nullptr; }
    // Drains the poses left in the pipeline (after the loops stop).
    void flush();

  private:
    // Collects poses from the pipeline (same thread as the link loop).
    struct Sink final : PoseSink {
        explicit Sink(Robot& r) : r_(r) {}
        void write(const fusion::PoseSample& p) override;
        Robot& r_;
    };
    struct LinkTask final : LoopTask {
        explicit LinkTask(Robot& r) : r_(r) {}
        bool run(hal::TimeNs deadline) override;
        Robot& r_;
    };
    // Drive commands in as they arrive (CommandLink::receive), on a thread
    // of its own: waits on the socket, never on the link loop.
    struct ReceiveTask final : LoopTask {
        explicit ReceiveTask(Robot& r) : r_(r) {}
        bool run(hal::TimeNs wait) override;
        Robot& r_;
    };
    struct SoftPwmTask final : LoopTask {
        SoftPwmTask(drivers::SoftPwm& p, hal::Clock& c) : pwm(p), clock(c) {}
        bool run(hal::TimeNs wait) override;
        drivers::SoftPwm& pwm;
        hal::Clock& clock;
    };
    // live: called by the link loop, loop rates over the last period.
    size_t format_status(char* out, size_t cap, bool live) const;
    size_t format_loops(char* out, size_t cap, hal::TimeNs now, bool live) const;

    RobotParams params_;
    hal::Clock& clock_;
    RobotDevices dev_;
    PoseSink* extra_sink_;
    Sink sink_{*this};
    Pipeline pipeline_;
    Telemetry telemetry_;
    std::optional<CommandLink> commands_;
    LinkTask link_task_{*this};
    ReceiveTask receive_task_{*this};
    std::vector<std::unique_ptr<SoftPwmTask>> pwm_tasks_;
    const Scheduler* sched_ = nullptr;
    fusion::PoseSample latest_;  // the current estimate
    bool have_latest_ = false;
    bool latest_sent_ = false;  // telemetry sends each estimate once
    hal::TimeNs last_station_command_ = INT64_MIN / 2;
    std::atomic<bool> route_done_{false};
    hal::TimeNs next_pose_ = 0, next_status_ = 0;
    std::atomic<hal::TimeNs> started_{-1};
    // For rates over the last status period (link loop only).
    mutable uint64_t last_activations_[16] = {};
    mutable hal::TimeNs last_status_t_ = 0;
    mutable PipelineStats last_vo_;  // the counters at the last live status
};

}  // namespace suelo
