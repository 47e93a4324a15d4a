// Time, as the firmware sees it: monotonic, in integer nanoseconds. Every
// timestamp in suelo is a TimeNs; where it comes from (a hal::Clock passed in
// by the caller) is the HAL's business, so tests and replays drive time.
#pragma once

#include <cstdint>

namespace suelo {

using TimeNs = int64_t;

constexpr TimeNs kNsPerUs = 1000;
constexpr TimeNs kNsPerMs = 1000 * 1000;
constexpr TimeNs kNsPerSec = 1000 * 1000 * 1000;

}  // namespace suelo
