// Linux clocks with absolute-deadline sleeps (clock_nanosleep
// TIMER_ABSTIME), so periodic loops do not accumulate drift: one class, the
// clock id its only difference.
#pragma once

#include <time.h>

#include "hal/clock.h"

namespace suelo::hal {

class PosixClock : public Clock {
  public:
    explicit PosixClock(clockid_t id) : id_(id) {}
    TimeNs now() const override;
    void sleep_until(TimeNs deadline) override;

  private:
    clockid_t id_;
};

// CLOCK_MONOTONIC: every loop and timestamp.
class LinuxClock final : public PosixClock {
  public:
    LinuxClock() : PosixClock(CLOCK_MONOTONIC) {}
};

// CLOCK_REALTIME: nanoseconds since 1970-01-01 UTC. Not for loops (it jumps
// when the time is set); for what must agree with other machines' clocks,
// such as MAVLink signing timestamps.
class RealtimeClock final : public PosixClock {
  public:
    RealtimeClock() : PosixClock(CLOCK_REALTIME) {}
};

}  // namespace suelo::hal
