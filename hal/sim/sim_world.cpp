#include "hal/sim/sim_world.h"

#include <algorithm>
#include <cerrno>
#include <cmath>

namespace suelo::sim {

SimWorld::SimWorld(const WorldParams& p, hal::TimeNs t0) : p_(p), rng_(p.seed) {
    now_.t = t0;
    history_[0] = now_;
    steps_ = 1;
}

double SimWorld::wheel_duty(int side) const {
    // L298N: IN_a high and IN_b low = forward at the enable's duty; the
    // other way round backward; equal inputs stop the motor.
    const bool a = line_[2 * side], b = line_[2 * side + 1];
    if (a == b) return 0.0;
    return (a ? 1.0 : -1.0) * enable_[side];
}

void SimWorld::advance_locked(hal::TimeNs t) {
    const double dt = 1e-9 * static_cast<double>(kStep);
    const double alpha = dt / (p_.motor_time_constant_s + dt);
    // Slip: a slowly varying relative error per wheel (1 s correlation).
    const double keep = std::exp(-dt / 1.0), kick = std::sqrt(1.0 - keep * keep);
    while (now_.t + kStep <= t) {
        slip_left_ = keep * slip_left_ + kick * p_.slip * normal_(rng_);
        slip_right_ = keep * slip_right_ + kick * p_.slip * normal_(rng_);
        const double dl = wheel_duty(0), dr = wheel_duty(1);
        const double target_l = dl * p_.max_wheel_speed_mps * p_.left_scale * (1.0 + slip_left_);
        const double target_r = dr * p_.max_wheel_speed_mps * p_.right_scale * (1.0 + slip_right_);
        v_left_ += alpha * (target_l - v_left_);
        v_right_ += alpha * (target_r - v_right_);
        const double v = 0.5 * (v_left_ + v_right_);
        const double w = (v_right_ - v_left_) / p_.wheel_base_m;
        // Exact arc over the step (midpoint heading).
        const double mid = now_.yaw + 0.5 * w * dt;
        now_.x += v * dt * std::cos(mid);
        now_.y += v * dt * std::sin(mid);
        now_.yaw += w * dt;
        now_.accel = (v - now_.v) / dt;
        now_.v = v;
        now_.omega = w;
        now_.activity = std::fabs(dl) + std::fabs(dr);
        now_.t += kStep;
        distance_ += std::fabs(v) * dt;
        history_[steps_++ % kHistory] = now_;
    }
}

BodyState SimWorld::at(hal::TimeNs t) {
    std::lock_guard<std::mutex> lock(mu_);
    if (t >= now_.t) {
        advance_locked(t);
        return now_;
    }
    // From the history: interpolated between the steps around t.
    const uint64_t back = static_cast<uint64_t>((now_.t - t + kStep - 1) / kStep);
    const uint64_t avail = std::min<uint64_t>(steps_ - 1, kHistory - 1);
    if (back > avail) return history_[(steps_ - 1 - avail) % kHistory];  // older than kept
    const BodyState& a = history_[(steps_ - 1 - back) % kHistory];
    const BodyState& b = history_[(steps_ - back) % kHistory];
    if (b.t <= a.t) return a;
    const double f = static_cast<double>(t - a.t) / static_cast<double>(b.t - a.t);
    BodyState s = b;
    s.t = t;
    s.x = a.x + f * (b.x - a.x);
    s.y = a.y + f * (b.y - a.y);
    s.yaw = a.yaw + f * (b.yaw - a.yaw);
    s.v = a.v + f * (b.v - a.v);
    s.omega = a.omega + f * (b.omega - a.omega);
    return s;
}

void SimWorld::set_line(int line, bool high, hal::TimeNs now) {
    std::lock_guard<std::mutex> lock(mu_);
    advance_locked(now);
    if (line >= 0 && line < 4) line_[line] = high;
}

void SimWorld::set_enable(int channel, double duty, hal::TimeNs now) {
    std::lock_guard<std::mutex> lock(mu_);
    advance_locked(now);
    if (channel >= 0 && channel < 2) enable_[channel] = duty;
}

double SimWorld::distance() {
    std::lock_guard<std::mutex> lock(mu_);
    return distance_;
}

int SimPwm::set_period_ns(uint32_t p) {
    if (p == 0 || duty_ > p) return -EINVAL;  // the kernel's rules
    period_ = p;
    apply();
    return 0;
}

int SimPwm::set_duty_ns(uint32_t d) {
    if (d > period_) return -EINVAL;
    duty_ = d;
    apply();
    return 0;
}

int SimPwm::enable(bool on) {
    if (on && period_ == 0) return -EINVAL;
    enabled_ = on;
    apply();
    return 0;
}

}  // namespace suelo::sim
