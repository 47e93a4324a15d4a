// Parameters from the configuration, shared by suelo run, sim and replay:
// the pipeline's (for a camera from the config or from a recording), the
// robot's and the drive's (app/robot_devices.h opens the devices).
#pragma once

#include <memory>
#include <string>

#include "base/camera_model.h"
#include "drivers/differential_drive.h"
#include "firmware/config/config.h"
#include "firmware/pipeline/pipeline.h"
#include "firmware/robot/robot.h"

namespace suelo {

PipelineParams pipeline_params(const Config& cfg, const CameraGeometry& camera, int width,
                               int height, bool use_imu);

// What follows the camera's frame rate: the frame loop's expected interval
// (outages are counted in it) and the spans the VO counts in frames.
// pipeline_params() applies camera.fps; a replay, the recording's rate.
void set_frame_rate(PipelineParams& p, double fps);

// Everything the Robot (suelo run, suelo sim) needs besides its devices.
RobotParams robot_params(const Config& cfg, const CameraGeometry& camera, int width, int height);

// The drive's limits, ramps and deadman from [motors].
drivers::DriveParams drive_params(const Config& cfg);

}  // namespace suelo
