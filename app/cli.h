// `suelo <command> [options]`: command table, usage texts and option parsing.
// Exit codes: 0 success, 1 failure (bad input, device error), 2 bad usage.
#pragma once

namespace suelo {

constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;
constexpr int kExitUsage = 2;

int cli_main(int argc, char** argv);

}  // namespace suelo
