// Parameters from the configuration, shared by suelo run, sim and replay:
// the pipeline's (for a camera from the config or from a recording), the
// drive's, and the telemetry socket.
#pragma once

#include <memory>
#include <string>

#include "drivers/differential_drive.h"
#include "firmware/config/config.h"
#include "firmware/pipeline/pipeline.h"
#include "firmware/robot/robot.h"
#include "hal/linux/udp_socket.h"
#include "base/camera_model.h"

namespace suelo {

PipelineParams pipeline_params(const Config& cfg, const CameraGeometry& camera, int width,
                               int height, bool use_imu);

// Everything the Robot (suelo run, suelo sim) needs besides its devices.
RobotParams robot_params(const Config& cfg, const CameraGeometry& camera, int width,
                         int height);

// The drive's limits, ramps and deadman from [motors].
drivers::DriveParams drive_params(const Config& cfg);

// The telemetry socket: bound to telemetry.udp_bind, sending to
// telemetry.udp_peer; `out` stays empty when udp_peer is empty. 0, or a
// negative errno with `error` naming the key.
int open_telemetry_socket(const Config& cfg, hal::Sys& sys, std::unique_ptr<hal::UdpSocket>& out,
                          std::string& error);

}  // namespace suelo
