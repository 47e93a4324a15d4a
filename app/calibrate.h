// `suelo calibrate DATASET [--distance METRES] [--save FILE] [--config FILE]`:
// the camera's mounting (yaw, offset from the rotation axis), the IMU's time
// offset to the camera and the gyro's scale from a recording of any
// textured floor (fusion/mount_calibration.h), the metric scale from the
// distance driven straight, each with its standard error; the recording
// replayed before and after, and the result saved as configuration.
#pragma once

namespace suelo {

// Exit codes as cli.h: 0, 1 (the recording cannot give the calibration:
// the message says what to record instead), 2 (usage).
int calibrate_main(int argc, char** argv);

}  // namespace suelo
