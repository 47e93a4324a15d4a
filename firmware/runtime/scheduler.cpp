#include "firmware/runtime/scheduler.h"

#include <cerrno>
#include <cstring>

#include "base/log.h"
#include "firmware/runtime/realtime.h"

namespace suelo {

Loop::Loop(const LoopSpec& spec, hal::Clock& clock, LoopTask& task)
    : spec_(spec),
      clock_(clock),
      task_(task),
      stats_(spec.period, spec.budget > 0 ? spec.budget : spec.period) {}

void Loop::start_at(hal::TimeNs first_deadline) {
    next_ = first_deadline;
}

void Loop::step() {
    if (spec_.kind == LoopKind::kPeriodic) {
        step_periodic();
    } else {
        poll_event(spec_.period > 0 ? 5 * spec_.period : 100 * hal::kNsPerMs);
    }
}

void Loop::step_periodic() {
    const hal::TimeNs deadline = next_;
    clock_.sleep_until(deadline);
    const hal::TimeNs woke = clock_.now();
    stats_.record_wake(deadline, woke);
    stats_.record_activation(woke);
    task_.run(deadline);
    const hal::TimeNs done = clock_.now();
    stats_.record_run(done - woke);
    next_ = deadline + spec_.period;
    if (done >= next_) {
        // Late: every deadline that has already passed is missed, not run in
        // a burst; the next one is the first still ahead, on the original grid.
        const int64_t missed = (done - next_) / spec_.period + 1;
        stats_.record_missed(static_cast<uint64_t>(missed));
        next_ += missed * spec_.period;
    }
}

void Loop::poll_event(hal::TimeNs wait) {
    hal::TimeNs started = clock_.now();
    if (!task_.run(wait)) return;
    const hal::TimeNs done = clock_.now();
    const hal::TimeNs event = task_.event_time();
    if (event >= started && event <= done) started = event;  // the wait is not work
    stats_.record_activation(started);
    stats_.record_run(done - started);
}

Scheduler::~Scheduler() {
    stop();
}

Loop& Scheduler::add(const LoopSpec& spec, LoopTask& task) {
    loops_.push_back(std::make_unique<Loop>(spec, clock_, task));
    return *loops_.back();
}

void Scheduler::thread_main(Loop& loop) {
    const LoopSpec& spec = loop.spec();
    int r = rt::set_fifo_priority(spec.fifo_priority);
    if (r < 0 && !warned_fifo_.exchange(true)) {
        LOG_WARN("sched", "SCHED_FIFO priority not permitted (%s): loops run SCHED_OTHER",
                 std::strerror(-r));
    }
    r = rt::pin_to_cpu(spec.cpu);
    if (r < 0 && !warned_cpu_.exchange(true)) {
        LOG_WARN("sched", "CPU affinity not applied (%s): loops float", std::strerror(-r));
    }
    while (running_.load(std::memory_order_acquire))
        loop.step();
}

int Scheduler::start(bool lock_memory) {
    if (running_.load()) return -EBUSY;
    if (lock_memory) {
        const int r = rt::lock_memory();
        if (r < 0)
            LOG_WARN("sched", "mlockall not permitted (%s): pages may fault", std::strerror(-r));
    }
    const hal::TimeNs t0 = clock_.now();
    for (auto& l : loops_)
        l->start_at(t0 + l->spec().period);
    running_.store(true, std::memory_order_release);
    for (auto& l : loops_) {
        Loop* lp = l.get();
        threads_.emplace_back([this, lp] { thread_main(*lp); });
    }
    return 0;
}

void Scheduler::stop() {
    running_.store(false, std::memory_order_release);
    for (auto& t : threads_) {
        if (t.joinable()) t.join();
    }
    threads_.clear();
}

void Scheduler::run_until(hal::TimeNs end) {
    if (!started_inline_) {
        const hal::TimeNs t0 = clock_.now();
        for (auto& l : loops_)
            l->start_at(t0 + l->spec().period);
        started_inline_ = true;
    }
    for (;;) {
        Loop* next = nullptr;
        for (auto& l : loops_) {
            if (l->spec().kind != LoopKind::kPeriodic) continue;
            if (!next || l->next_deadline() < next->next_deadline()) next = l.get();
        }
        for (auto& l : loops_) {
            if (l->spec().kind == LoopKind::kEvent) l->poll_event(0);
        }
        if (!next || next->next_deadline() > end) break;
        next->step();
    }
    if (clock_.now() < end) clock_.sleep_until(end);
}

void Scheduler::print_summary(FILE* out) const {
    std::fprintf(out, "%-12s %8s %10s %10s %10s %10s %10s %10s %9s %7s %6s\n", "loop", "runs",
                 "period_ms", "jit_min_us", "jit_mean", "jit_max", "jit_p99", "run_max_us",
                 "overruns", "missed", "load%");
    for (const auto& l : loops_) {
        const LoopSummary s = l->stats().summary();
        std::fprintf(
            out, "%-12s %8llu %10.3f %10.1f %10.1f %10.1f %10.1f %10.1f %9llu %7llu %6.2f\n",
            l->spec().name, static_cast<unsigned long long>(s.activations), s.period_mean / 1e6,
            s.jitter_min / 1e3, s.jitter_mean / 1e3, s.jitter_max / 1e3, s.jitter_p99 / 1e3,
            s.run_max / 1e3, static_cast<unsigned long long>(s.overruns),
            static_cast<unsigned long long>(s.missed_deadlines), 100.0 * s.load);
    }
}

}  // namespace suelo
