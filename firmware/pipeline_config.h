// The pipeline's parameters from the configuration, for a camera whose
// geometry comes from the config (the robot) or from a recording (replay).
#pragma once

#include "firmware/config.h"
#include "firmware/pipeline.h"
#include "vo/camera_model.h"

namespace suelo {

PipelineParams pipeline_params(const Config& cfg, const vo::CameraGeometry& camera, int width,
                               int height, bool use_imu);

}  // namespace suelo
