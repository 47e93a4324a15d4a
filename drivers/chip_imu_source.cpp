#include "drivers/chip_imu_source.h"

namespace suelo::drivers {

int ChipImuSource::poll(hal::ImuSample& out) {
    Vec3Sample a, m, g;
    if (accel_.poll(a) == 1) {
        last_accel_ = a;
        have_accel_ = true;
    }
    if (mag_.poll(m) == 1) {
        mag_sample_.t = m.t;
        for (int i = 0; i < 3; ++i)
            mag_sample_.field[i] = m.v[i];
        mag_new_ = true;
    }
    const int got = gyro_.poll(g);
    pub_gyro_.store(gyro_.health());
    pub_accel_.store(accel_.health());
    pub_mag_.store(mag_.health());
    if (got != 1) return 0;
    out.t = g.t;
    for (int i = 0; i < 3; ++i) {
        out.gyro[i] = g.v[i];
        out.accel[i] = last_accel_.v[i];
    }
    out.accel_valid =
        have_accel_ && accel_.health().healthy() && clock_.now() - last_accel_.t <= kAccelStale;
    return 1;
}

void ChipImuSource::Published::store(const SensorHealth& h) {
    constexpr auto r = std::memory_order_relaxed;
    state.store(h.state, r);
    samples.store(h.samples, r);
    bus_errors.store(h.bus_errors, r);
    resets.store(h.resets, r);
    config_mismatches.store(h.config_mismatches, r);
    configure_failures.store(h.configure_failures, r);
    identity_failures.store(h.identity_failures, r);
    stuck.store(h.stuck, r);
}

SensorHealth ChipImuSource::Published::load() const {
    constexpr auto r = std::memory_order_relaxed;
    SensorHealth h;
    h.state = state.load(r);
    h.samples = samples.load(r);
    h.bus_errors = bus_errors.load(r);
    h.resets = resets.load(r);
    h.config_mismatches = config_mismatches.load(r);
    h.configure_failures = configure_failures.load(r);
    h.identity_failures = identity_failures.load(r);
    h.stuck = stuck.load(r);
    return h;
}

ChipImuSource::Health ChipImuSource::health() const {
    return Health{pub_gyro_.load(), pub_accel_.load(), pub_mag_.load()};
}

bool ChipImuSource::take_mag(hal::MagSample& out) {
    if (!mag_new_) return false;
    out = mag_sample_;
    mag_new_ = false;
    return true;
}

}  // namespace suelo::drivers
