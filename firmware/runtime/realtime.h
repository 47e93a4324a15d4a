// Real-time settings for the calling thread or process: SCHED_FIFO priority,
// CPU affinity, mlockall. Each returns 0 or a negative errno; callers decide
// whether to warn (an unprivileged host run is not an error).
#pragma once

namespace suelo::rt {

int set_fifo_priority(int priority);  // 1..99; 0 leaves the thread SCHED_OTHER
int pin_to_cpu(int cpu);              // -1 leaves affinity alone
int lock_memory();                    // mlockall(MCL_CURRENT | MCL_FUTURE)

}  // namespace suelo::rt
