#include "hal/linux/clock_linux.h"

#include <cerrno>

namespace suelo::hal {

TimeNs PosixClock::now() const {
    timespec ts{};
    clock_gettime(id_, &ts);
    return static_cast<TimeNs>(ts.tv_sec) * kNsPerSec + ts.tv_nsec;
}

void PosixClock::sleep_until(TimeNs deadline) {
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(deadline / kNsPerSec);
    ts.tv_nsec = static_cast<long>(deadline % kNsPerSec);
    while (clock_nanosleep(id_, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
}

}  // namespace suelo::hal
