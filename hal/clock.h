// Time, as the firmware sees it: one monotonic clock in integer nanoseconds.
// Every timestamp in suelo is a TimeNs from a Clock passed in by the caller,
// so tests and replays drive time themselves.
#pragma once

#include <cstdint>

namespace suelo::hal {

using TimeNs = int64_t;

constexpr TimeNs kNsPerUs = 1000;
constexpr TimeNs kNsPerMs = 1000 * 1000;
constexpr TimeNs kNsPerSec = 1000 * 1000 * 1000;

class Clock {
  public:
    virtual ~Clock() = default;
    // Monotonic time since an arbitrary origin.
    virtual TimeNs now() const = 0;
    // Sleeps until now() >= deadline (returns at once if already past).
    virtual void sleep_until(TimeNs deadline) = 0;
};

}  // namespace suelo::hal
