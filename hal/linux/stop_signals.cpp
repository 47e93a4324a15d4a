#include "hal/linux/stop_signals.h"

#include <pthread.h>

#include <cerrno>
#include <ctime>
#include <initializer_list>

namespace suelo::hal {

StopSignals::StopSignals() {
    sigemptyset(&set_);
    for (int sig : {SIGINT, SIGTERM, SIGHUP})
        sigaddset(&set_, sig);
    pthread_sigmask(SIG_BLOCK, &set_, &old_mask_);
    struct sigaction ignore {};
    ignore.sa_handler = SIG_IGN;
    sigaction(SIGPIPE, &ignore, nullptr);
}

StopSignals::~StopSignals() {
    // The run is over and its files are written: a late signal is answered.
    while (taken() > 0) {
    }
    pthread_sigmask(SIG_SETMASK, &old_mask_, nullptr);
}

int StopSignals::wait_for(TimeNs timeout) {
    const timespec wait{static_cast<time_t>(timeout / kNsPerSec),
                        static_cast<long>(timeout % kNsPerSec)};
    for (;;) {
        const int sig = sigtimedwait(&set_, nullptr, &wait);
        if (sig > 0) return sig;
        if (errno != EINTR) return 0;  // EAGAIN: none came
    }
}

}  // namespace suelo::hal
