// CLOCK_MONOTONIC with absolute-deadline sleeps (clock_nanosleep
// TIMER_ABSTIME), so periodic loops do not accumulate drift.
#pragma once

#include "hal/clock.h"

namespace suelo::hal {

class LinuxClock final : public Clock {
  public:
    TimeNs now() const override;
    void sleep_until(TimeNs deadline) override;
};

// CLOCK_REALTIME: nanoseconds since 1970-01-01 UTC. Not for loops (it jumps
// when the time is set); for what must agree with other machines' clocks,
// such as MAVLink signing timestamps.
class RealtimeClock final : public Clock {
  public:
    TimeNs now() const override;
    void sleep_until(TimeNs deadline) override;
};

}  // namespace suelo::hal
