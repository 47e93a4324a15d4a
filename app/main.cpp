// The robot's suelo (make arm: build/armhf/suelo, the one deployed): the
// robot's commands alone, no simulator, sweep, mosaic or benchmark code.
#include "app/cli.h"

int main(int argc, char** argv) {
    return suelo::cli_main(argc, argv, {nullptr, 0});
}
