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

}  // namespace suelo::hal
