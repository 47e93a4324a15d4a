// Fixed-rate scheduler (after ArduPilot's task table): each loop is a task
// with a name, a period, a run-time budget and real-time settings. Periodic
// loops sleep to absolute deadlines on the HAL clock, so they never drift;
// event loops (the frame loop) are driven by their source and only measured.
//
// Two ways to run the same loops:
//  - start()/stop(): one thread per loop, for the robot and --realtime runs;
//  - run_until(): single-threaded, in deadline order, on whatever clock the
//    loops were given (a fake or replay clock), for tests, replay and the
//    simulator. Same code, deterministic.
#pragma once

#include <atomic>
#include <cstdio>
#include <memory>
#include <thread>
#include <vector>

#include "firmware/runtime/loop_stats.h"
#include "hal/clock.h"

namespace suelo {

class LoopTask {
  public:
    virtual ~LoopTask() = default;
    // Periodic loops: called once per period with the deadline it was due at;
    // the return value is ignored. Event loops: wait for the next event for at
    // most `wait` (bounded, so stop() is honoured) and return true when one
    // was handled.
    virtual bool run(hal::TimeNs deadline_or_wait) = 0;
    // Event loops: when the event handled by the last run() arrived (0:
    // unknown), so that the wait for it does not count as run time.
    virtual hal::TimeNs event_time() const { return 0; }
};

enum class LoopKind { kPeriodic, kEvent };

struct LoopSpec {
    const char* name = "";
    LoopKind kind = LoopKind::kPeriodic;
    hal::TimeNs period = 0;  // periodic: the period; event: the expected interval
    hal::TimeNs budget = 0;  // max run time before it counts as an overrun (0: period)
    int fifo_priority = 0;   // 0: SCHED_OTHER
    int cpu = -1;            // -1: any
};

class Loop {
  public:
    Loop(const LoopSpec& spec, hal::Clock& clock, LoopTask& task);

    // Periodic: first deadline. Event: the time accounting starts.
    void start_at(hal::TimeNs first_deadline);
    // One cycle: periodic loops sleep until the deadline, run, account and
    // schedule the next deadline (skipping any already missed, so the phase
    // is kept); event loops wait for one event.
    void step();
    // Event loops only: wait at most `wait` for one event.
    void poll_event(hal::TimeNs wait);
    hal::TimeNs next_deadline() const { return next_; }
    const LoopSpec& spec() const { return spec_; }
    const LoopStats& stats() const { return stats_; }

  private:
    void step_periodic();

    LoopSpec spec_;
    hal::Clock& clock_;
    LoopTask& task_;
    LoopStats stats_;
    hal::TimeNs next_ = 0;
};

class Scheduler {
  public:
    explicit Scheduler(hal::Clock& clock) : clock_(clock) {}
    ~Scheduler();
    Scheduler(const Scheduler&) = delete;
    Scheduler& operator=(const Scheduler&) = delete;

    // Adds a loop before start. The task must outlive the scheduler.
    Loop& add(const LoopSpec& spec, LoopTask& task);

    // Threaded mode. Real-time settings that are not permitted fall back with
    // one warning each. Returns 0 or a negative errno.
    int start(bool lock_memory);
    void stop();
    bool running() const { return running_.load(); }

    // Inline mode: steps periodic loops in deadline order until the clock
    // reaches `end` (event loops are polled with zero wait between them).
    void run_until(hal::TimeNs end);

    const std::vector<std::unique_ptr<Loop>>& loops() const { return loops_; }
    void print_summary(FILE* out) const;

  private:
    void thread_main(Loop& loop);

    hal::Clock& clock_;
    std::vector<std::unique_ptr<Loop>> loops_;
    std::vector<std::thread> threads_;
    std::atomic<bool> running_{false};
    std::atomic<bool> warned_fifo_{false};
    std::atomic<bool> warned_cpu_{false};
    bool started_inline_ = false;
};

}  // namespace suelo
