// The robot camera's model from the [camera] section (replays take the
// dataset's sensor.yaml instead).
#pragma once

#include "base/camera_model.h"
#include "firmware/config/config.h"

namespace suelo {

CameraGeometry camera_from_config(const Config& cfg);

}  // namespace suelo
