// Real-clock jitter of the scheduler's periodic loops on this machine: the
// firmware's loop set (IMU 100 Hz, integrator 10 Hz, telemetry 20 Hz) plus a
// 1 kHz stress loop, all on their own threads with absolute-deadline sleeps.
// Prints the per-loop table; numbers only, no pass/fail.
//   bench_jitter [seconds]
#include <cstdio>
#include <cstdlib>

#include "firmware/runtime/scheduler.h"
#include "hal/linux/clock_linux.h"

using namespace suelo;
using hal::kNsPerMs;

namespace {

// A little work per run so run times are not all zero.
struct Spin : LoopTask {
    explicit Spin(int n) : iterations(n) {}
    bool run(hal::TimeNs) override {
        volatile double acc = 0;
        for (int i = 0; i < iterations; ++i)
            acc = acc + i * 0.5;
        return true;
    }
    int iterations;
};

LoopSpec spec(const char* name, hal::TimeNs period, int prio) {
    LoopSpec s;
    s.name = name;
    s.period = period;
    s.fifo_priority = prio;
    return s;
}

}  // namespace

int main(int argc, char** argv) {
    const double seconds = argc > 1 ? std::atof(argv[1]) : 3.0;
    hal::LinuxClock clock;
    Scheduler sched(clock);
    Spin imu(2000), integrator(500), telemetry(5000), stress(200);
    sched.add(spec("imu", 10 * kNsPerMs, 80), imu);
    sched.add(spec("integrator", 100 * kNsPerMs, 75), integrator);
    sched.add(spec("telemetry", 50 * kNsPerMs, 0), telemetry);
    sched.add(spec("stress_1khz", kNsPerMs, 60), stress);
    std::printf("bench_jitter: %.1f s of real-clock scheduling (SCHED_FIFO where permitted)\n",
                seconds);
    if (sched.start(false) < 0) return 1;
    clock.sleep_until(clock.now() + static_cast<hal::TimeNs>(seconds * 1e9));
    sched.stop();
    sched.print_summary(stdout);
    return 0;
}
