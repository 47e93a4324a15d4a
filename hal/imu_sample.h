// One IMU reading, timestamped where it was taken (HAL clock, ns).
#pragma once

#include "hal/clock.h"

namespace suelo::hal {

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

// Where the IMU loop gets its samples: the chip drivers on the robot, a
// recorded dataset in replay, the simulator in sim.
class ImuSource {
  public:
    virtual ~ImuSource() = default;
    // 1 with `out` filled, 0 when no new sample is due yet, or a negative errno.
    virtual int poll(ImuSample& out) = 0;
    // The same for the magnetometer (0 when there is none).
    virtual int poll_mag(MagSample&) { return 0; }
};

}  // namespace suelo::hal
