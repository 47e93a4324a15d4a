// TUM trajectory files ("t x y z qx qy qz qw" per line, seconds and metres,
// '#' comments), as suelo replay and sim write them and the TUM RGB-D
// benchmark's tools read them.
#pragma once

#include <string>
#include <vector>

#include "hal/clock.h"

namespace suelo::hal {

struct TumPose {
    TimeNs t = 0;
    double x = 0, y = 0, z = 0;
    double roll = 0, pitch = 0, yaw = 0;  // of the quaternion (ZYX, base/rotation.h), radians
};

// Reads every pose of `path`. False, with "path:line: reason" or why the
// file cannot be read in `error`, for a line that is not eight finite
// numbers, a time outside 0..2^62 ns or not increasing, or a quaternion
// far from unit length. An empty file is read (no poses): the caller says
// what that means for it.
bool read_tum(const std::string& path, std::vector<TumPose>& out, std::string& error);

}  // namespace suelo::hal
