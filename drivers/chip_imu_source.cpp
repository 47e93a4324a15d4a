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
    if (gyro_.poll(g) != 1) return 0;
    out.t = g.t;
    for (int i = 0; i < 3; ++i) {
        out.gyro[i] = g.v[i];
        out.accel[i] = last_accel_.v[i];
    }
    out.accel_valid =
        have_accel_ && accel_.health().healthy() && clock_.now() - last_accel_.t <= kAccelStale;
    return 1;
}

bool ChipImuSource::take_mag(hal::MagSample& out) {
    if (!mag_new_) return false;
    out = mag_sample_;
    mag_new_ = false;
    return true;
}

}  // namespace suelo::drivers
