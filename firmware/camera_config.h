// The robot camera's model from the [camera] section (replays take the
// dataset's sensor.yaml instead).
#pragma once

#include "firmware/config.h"
#include "vo/camera_model.h"

namespace suelo {

vo::CameraGeometry camera_from_config(const Config& cfg);

}  // namespace suelo
