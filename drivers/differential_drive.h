// Differential drive on two L298N motors: (v, omega) commands, or the
// thesis's four motions (forward, back, turn clockwise / counter-clockwise
// in place), with speed limits, acceleration ramps and a deadman.
//
//   v_left  = v - omega * wheel_base / 2      duty = v_wheel / max_wheel_speed
//   v_right = v + omega * wheel_base / 2
// A command beyond what the wheels can do is scaled down as a whole, so the
// robot keeps the commanded curvature. update() runs at a fixed rate (the
// drive loop) and moves (v, omega) towards the target at the configured
// accelerations. No valid command for `deadman` stops the motors at once
// (no ramp); so do stop() and emergency_stop().
#pragma once

#include <cstdint>

#include "drivers/l298n.h"
#include "hal/clock.h"

namespace suelo::drivers {

enum class Motion : uint8_t { kStop, kForward, kBackward, kTurnClockwise, kTurnCounterClockwise };

struct DriveParams {
    double wheel_base_m = 0.12;         // distance between the wheels' contact points
    double max_wheel_speed_mps = 0.30;  // wheel speed at 100 % duty
    double max_speed_mps = 0.15;        // |v| limit
    double max_turn_rate_rps = 1.57;    // |omega| limit (90 deg/s)
    double accel_mps2 = 0.5;            // ramp of v
    double angular_accel_rps2 = 6.28;   // ramp of omega
    double motion_fraction = 0.5;       // four motions: this fraction of the limits
    double min_duty = 0.0;              // below this the motor stalls: jump to it or 0
    hal::TimeNs deadman = 300 * hal::kNsPerMs;
};

struct DriveCommand {
    double v = 0.0;      // m/s, forward positive
    double omega = 0.0;  // rad/s, counter-clockwise (left) positive
};

struct DriveStatus {
    DriveCommand target, current;
    double left_duty = 0.0, right_duty = 0.0;
    uint64_t commands = 0;
    uint64_t deadman_stops = 0;
    uint64_t limited = 0;  // commands clipped to the limits
    uint64_t motor_faults = 0;
    bool stopped_by_deadman = false;
};

// The motion's command at the given limits.
DriveCommand motion_command(Motion m, const DriveParams& p);

class DifferentialDrive {
  public:
    DifferentialDrive(L298nMotor& left, L298nMotor& right, const DriveParams& params);

    // A new target (from the station, the route follower...) at time now.
    void command(const DriveCommand& c, hal::TimeNs now);
    void command(Motion m, hal::TimeNs now) { command(motion_command(m, params_), now); }
    // Ramps towards the target, checks the deadman, drives the motors.
    // Returns 0 or the first motor error.
    int update(hal::TimeNs now);
    // Stops both motors now and forgets the target.
    int stop();
    DriveStatus status() const;

  private:
    int drive(double left, double right);

    L298nMotor& left_;
    L298nMotor& right_;
    DriveParams params_;
    DriveCommand target_, current_;
    hal::TimeNs last_command_ = 0;
    hal::TimeNs last_update_ = 0;
    bool have_command_ = false;
    bool deadman_stopped_ = false;
    uint64_t commands_ = 0, deadman_stops_ = 0, limited_ = 0;
};

}  // namespace suelo::drivers
