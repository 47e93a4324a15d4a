#include "hal/linux/clock_linux.h"

#include <time.h>

#include <cerrno>

namespace suelo::hal {

TimeNs LinuxClock::now() const {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<TimeNs>(ts.tv_sec) * kNsPerSec + ts.tv_nsec;
}

void LinuxClock::sleep_until(TimeNs deadline) {
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(deadline / kNsPerSec);
    ts.tv_nsec = static_cast<long>(deadline % kNsPerSec);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
}

TimeNs RealtimeClock::now() const {
    timespec ts{};
    clock_gettime(CLOCK_REALTIME, &ts);
    return static_cast<TimeNs>(ts.tv_sec) * kNsPerSec + ts.tv_nsec;
}

void RealtimeClock::sleep_until(TimeNs deadline) {
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(deadline / kNsPerSec);
    ts.tv_nsec = static_cast<long>(deadline % kNsPerSec);
    while (clock_nanosleep(CLOCK_REALTIME, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
}

}  // namespace suelo::hal
