// `suelo <command> [options]`: command table, usage texts and option parsing.
// Exit codes: 0 success, 1 failure (bad input, device error), 2 bad usage.
#pragma once

#include <cstddef>

namespace suelo {

constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;
constexpr int kExitUsage = 2;

struct Command;  // app/command.h

// A build's commands beyond the robot's.
struct CommandList {
    const Command* begin;
    size_t size;
};

// Runs `suelo <command>`: the robot's commands (run, record, replay, map,
// calibrate, config, ...) and `extra` (app/laptop/commands.h: sim, sweep,
// mosaic, ...). A laptop command missing from `extra` is refused (usage),
// naming the build that has it. The robot's binary (app/main.cpp) passes
// none, the laptop's (app/laptop/main.cpp) its own.
int cli_main(int argc, char** argv, CommandList extra);

}  // namespace suelo
