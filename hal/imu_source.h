// Where the IMU loop gets its samples (base/imu_sample.h): the chip drivers
// on the robot, a recorded dataset in replay, the simulator in sim.
#pragma once

#include "base/imu_sample.h"

namespace suelo::hal {

using suelo::ImuSample;
using suelo::MagSample;

class ImuSource {
  public:
    virtual ~ImuSource() = default;
    // 1 with `out` filled, 0 when no new sample is due yet, or a negative errno.
    virtual int poll(ImuSample& out) = 0;
    // The same for the magnetometer (0 when there is none).
    virtual int poll_mag(MagSample&) { return 0; }
};

}  // namespace suelo::hal
