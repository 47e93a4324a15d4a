// The laptop's commands: sim, error-surface, optimizers, sweep, mosaic and
// (where libwebsockets is, SUELO_HAVE_STATION) station. Linked into the
// laptop's suelo (app/laptop/main.cpp), never into the robot's.
#pragma once

#include "app/cli.h"

namespace suelo {

CommandList laptop_commands();

}  // namespace suelo
