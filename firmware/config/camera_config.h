// The robot camera's model from the [camera] section (replays take the
// dataset's sensor.yaml instead).
#pragma once

#include "firmware/config/config.h"
#include "base/camera_model.h"

namespace suelo {

CameraGeometry camera_from_config(const Config& cfg);

}  // namespace suelo
