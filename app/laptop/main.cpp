// The laptop's suelo (make: build/host/suelo): the robot's commands and the
// laptop's (sim, sweep, mosaic, error-surface, optimizers, station).
#include "app/laptop/commands.h"

int main(int argc, char** argv) {
    return suelo::cli_main(argc, argv, suelo::laptop_commands());
}
