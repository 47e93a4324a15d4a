#include "firmware/runtime/realtime.h"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>

namespace suelo::rt {

int set_fifo_priority(int priority) {
    if (priority <= 0) return 0;
    sched_param sp{};
    sp.sched_priority = priority;
    return -pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
}

int pin_to_cpu(int cpu) {
    if (cpu < 0) return 0;
    if (cpu >= CPU_SETSIZE) return -EINVAL;
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    return -pthread_setaffinity_np(pthread_self(), sizeof set, &set);
}

int lock_memory() {
    return mlockall(MCL_CURRENT | MCL_FUTURE) == 0 ? 0 : -errno;
}

}  // namespace suelo::rt
