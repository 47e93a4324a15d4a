// The clock interface: one monotonic clock in integer nanoseconds (TimeNs,
// base/time.h), passed in by the caller so tests and replays drive time.
#pragma once

#include "base/time.h"

namespace suelo::hal {

using suelo::kNsPerMs;
using suelo::kNsPerSec;
using suelo::kNsPerUs;
using suelo::TimeNs;

class Clock {
  public:
    virtual ~Clock() = default;
    // Monotonic time since an arbitrary origin.
    virtual TimeNs now() const = 0;
    // Sleeps until now() >= deadline (returns at once if already past).
    virtual void sleep_until(TimeNs deadline) = 0;
};

}  // namespace suelo::hal
