#include "drivers/differential_drive.h"

#include <algorithm>
#include <cmath>

namespace suelo::drivers {
namespace {

double approach(double from, double to, double max_step) {
    if (to > from) return std::min(to, from + max_step);
    return std::max(to, from - max_step);
}

}  // namespace

DriveCommand motion_command(Motion m, const DriveParams& p) {
    const double v = p.motion_fraction * p.max_speed_mps;
    const double w = p.motion_fraction * p.max_turn_rate_rps;
    switch (m) {
        case Motion::kForward:
            return {v, 0.0};
        case Motion::kBackward:
            return {-v, 0.0};
        case Motion::kTurnClockwise:
            return {0.0, -w};
        case Motion::kTurnCounterClockwise:
            return {0.0, w};
        case Motion::kStop:
            break;
    }
    return {0.0, 0.0};
}

DifferentialDrive::DifferentialDrive(L298nMotor& left, L298nMotor& right, const DriveParams& params)
    : left_(left), right_(right), params_(params) {}

void DifferentialDrive::command(const DriveCommand& c, hal::TimeNs now) {
    DriveCommand t = c;
    if (!std::isfinite(t.v)) t.v = 0.0;
    if (!std::isfinite(t.omega)) t.omega = 0.0;
    const DriveCommand before = t;
    t.v = std::clamp(t.v, -params_.max_speed_mps, params_.max_speed_mps);
    t.omega = std::clamp(t.omega, -params_.max_turn_rate_rps, params_.max_turn_rate_rps);
    if (t.v != before.v || t.omega != before.omega) ++limited_;
    target_ = t;
    last_command_ = now;
    have_command_ = true;
    deadman_stopped_ = false;
    ++commands_;
}

int DifferentialDrive::update(hal::TimeNs now) {
    const double dt = last_update_ > 0
                          ? std::clamp(1e-9 * static_cast<double>(now - last_update_), 0.0, 0.5)
                          : 0.0;
    last_update_ = now;
    if (have_command_ && now - last_command_ > params_.deadman) {
        // The station went quiet: stop now, no ramp.
        have_command_ = false;
        deadman_stopped_ = true;
        ++deadman_stops_;
        target_ = current_ = DriveCommand{};
        return drive(0.0, 0.0);
    }
    current_.v = approach(current_.v, target_.v, params_.accel_mps2 * dt);
    current_.omega = approach(current_.omega, target_.omega, params_.angular_accel_rps2 * dt);
    const double half = 0.5 * params_.wheel_base_m * current_.omega;
    double l = (current_.v - half) / params_.max_wheel_speed_mps;
    double r = (current_.v + half) / params_.max_wheel_speed_mps;
    const double peak = std::max(std::fabs(l), std::fabs(r));
    if (peak > 1.0) {  // keep the curvature
        l /= peak;
        r /= peak;
    }
    return drive(l, r);
}

int DifferentialDrive::drive(double left, double right) {
    auto deadband = [&](double d) {
        if (d == 0.0 || params_.min_duty <= 0.0) return d;
        if (std::fabs(d) < 0.5 * params_.min_duty) return 0.0;
        return std::copysign(std::max(std::fabs(d), params_.min_duty), d);
    };
    const int rl = left_.set(deadband(left));
    const int rr = right_.set(deadband(right));
    return rl < 0 ? rl : rr;
}

int DifferentialDrive::stop() {
    target_ = current_ = DriveCommand{};
    have_command_ = false;
    return drive(0.0, 0.0);
}

DriveStatus DifferentialDrive::status() const {
    DriveStatus s;
    s.target = target_;
    s.current = current_;
    s.left_duty = left_.duty();
    s.right_duty = right_.duty();
    s.commands = commands_;
    s.deadman_stops = deadman_stops_;
    s.limited = limited_;
    s.motor_faults = left_.faults() + right_.faults();
    s.stopped_by_deadman = deadman_stopped_;
    return s;
}

}  // namespace suelo::drivers
