#include "hal/sim/sim_imu.h"

#include <cmath>

namespace suelo::sim {
namespace {

constexpr hal::TimeNs kGyroPeriod = hal::kNsPerSec / 95;
constexpr hal::TimeNs kAccelPeriod = hal::kNsPerSec / 100;
constexpr hal::TimeNs kMagPeriod = hal::kNsPerSec / 30;
constexpr double kG = 9.80665;

}  // namespace

SimImuBus::SimImuBus(const ImuParams& p, SimWorld& world, hal::Clock& clock)
    : p_(p), world_(world), clock_(clock), rng_(p.seed) {
    bus_.attach(p.gyro_address, gyro_);
    bus_.attach(p.accel_address, accel_);
    bus_.attach(p.mag_address, mag_);
}

int SimImuBus::transfer(uint8_t address, const uint8_t* tx, size_t tx_len, uint8_t* rx,
                        size_t rx_len) {
    feed(clock_.now());
    return bus_.transfer(address, tx, tx_len, rx, rx_len);
}

void SimImuBus::feed(hal::TimeNs now) {
    if (!started_) {
        next_gyro_ = now + kGyroPeriod;
        next_accel_ = now + kAccelPeriod;
        next_mag_ = now + kMagPeriod;
        started_ = true;
    }
    // Only the newest sample of each chip matters (the registers hold one),
    // but every due one is drawn so the noise sequence does not depend on
    // how often the firmware polls.
    while (next_gyro_ <= now) {
        const BodyState s = world_.at(next_gyro_ - p_.delay_ns);
        const double w = (1.0 + p_.gyro_scale_error) * s.omega * 180.0 / M_PI;
        gyro_.sample(p_.gyro_bias_dps[0] + n(p_.gyro_noise_dps),
                     p_.gyro_bias_dps[1] + n(p_.gyro_noise_dps),
                     w + p_.gyro_bias_dps[2] + n(p_.gyro_noise_dps));
        next_gyro_ += kGyroPeriod;
    }
    while (next_accel_ <= now) {
        const BodyState s = world_.at(next_accel_ - p_.delay_ns);
        // Specific force in the body frame (x forward, y left, z up): the
        // forward acceleration, the centripetal one, and the floor's push.
        const double ax = s.accel / kG, ay = s.v * s.omega / kG;
        accel_.sample(ax + p_.accel_bias_g[0] + n(p_.accel_noise_g),
                      ay + p_.accel_bias_g[1] + n(p_.accel_noise_g),
                      1.0 + p_.accel_bias_g[2] + n(p_.accel_noise_g));
        next_accel_ += kAccelPeriod;
    }
    while (next_mag_ <= now) {
        const BodyState s = world_.at(next_mag_ - p_.delay_ns);
        const double north = p_.mag_north_deg * M_PI / 180.0 - s.yaw;  // in the body frame
        const double d = p_.motor_disturbance_gauss * s.activity;
        mag_.sample(p_.mag_horizontal_gauss * std::cos(north) + p_.mag_hard_iron[0] + 0.6 * d +
                        n(p_.mag_noise_gauss),
                    p_.mag_horizontal_gauss * std::sin(north) + p_.mag_hard_iron[1] + 0.3 * d +
                        n(p_.mag_noise_gauss),
                    -p_.mag_down_gauss + p_.mag_hard_iron[2] + 0.74 * d + n(p_.mag_noise_gauss));
        next_mag_ += kMagPeriod;
    }
}

}  // namespace suelo::sim
