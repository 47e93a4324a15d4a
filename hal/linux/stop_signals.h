// The signals that end a run (SIGINT, SIGTERM, SIGHUP), taken synchronously:
// blocked from construction, before any thread starts, so every thread
// inherits the mask and none is interrupted; the owner asks with taken()
// (no wait) or wait_for() (bounded), and ends the run with its files
// written. SIGPIPE is ignored for good (a reader of stdout that goes away
// is a write error, not a death). The destructor restores the mask after
// answering any late signal. One per process, made by the command's main.
#pragma once

#include <signal.h>

#include "hal/clock.h"

namespace suelo::hal {

class StopSignals {
  public:
    StopSignals();
    ~StopSignals();
    StopSignals(const StopSignals&) = delete;
    StopSignals& operator=(const StopSignals&) = delete;

    // The signal taken (> 0), or 0 when none came.
    int taken() { return wait_for(0); }
    // Waits at most `timeout` for one: the signal, or 0.
    int wait_for(TimeNs timeout);
    const sigset_t& set() const { return set_; }

  private:
    sigset_t set_, old_mask_;
};

}  // namespace suelo::hal
