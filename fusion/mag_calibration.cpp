#include "fusion/mag_calibration.h"

#include <cstdio>

namespace suelo::fusion {

void MagCalibration::add(const double f[3]) {
    for (int i = 0; i < 3; ++i) {
        if (f[i] < lo_[i]) lo_[i] = f[i];
        if (f[i] > hi_[i]) hi_[i] = f[i];
    }
    ++n_;
}

bool MagCalibration::solve(double offset[3], std::string& why, double min_span) const {
    if (n_ < 20) {
        why = "too few samples (" + std::to_string(n_) + "): record a full turn in place";
        return false;
    }
    for (int i = 0; i < 2; ++i) {
        if (hi_[i] - lo_[i] < min_span) {
            char buf[160];
            std::snprintf(buf, sizeof buf,
                          "the %c axis only spans %.3f gauss (need %.2f): turn the robot a full "
                          "circle in place",
                          "xy"[i], hi_[i] - lo_[i], min_span);
            why = buf;
            return false;
        }
    }
    for (int i = 0; i < 2; ++i)
        offset[i] = 0.5 * (lo_[i] + hi_[i]);
    // A turn in place does not move z; its centre would also remove the
    // earth's vertical field, so z is only solved from a 3-D tumble.
    offset[2] = hi_[2] - lo_[2] >= min_span ? 0.5 * (lo_[2] + hi_[2]) : 0.0;
    return true;
}

}  // namespace suelo::fusion
