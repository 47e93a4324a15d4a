// One IMU reading, timestamped where it was taken (monotonic, ns).
#pragma once

#include "base/time.h"

namespace suelo {

struct ImuSample {
    TimeNs t = 0;
    double gyro[3] = {0, 0, 0};   // rad/s, body frame
    double accel[3] = {0, 0, 0};  // m/s^2, body frame
    bool accel_valid = true;      // false: the accelerometer is not delivering
};

struct MagSample {
    TimeNs t = 0;
    double field[3] = {0, 0, 0};  // gauss, body frame
};

}  // namespace suelo
