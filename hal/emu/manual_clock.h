// A clock stepped by hand: the simulator's time and the tests'. sleep_until()
// jumps time to the deadline (plus an optional wake-up latency the caller
// sets), so loops run instantly and deterministically; advance() simulates
// work inside a task.
#pragma once

#include <atomic>

#include "hal/clock.h"

namespace suelo::hal {

class ManualClock final : public Clock {
  public:
    explicit ManualClock(TimeNs start = 0) : now_(start) {}
    TimeNs now() const override { return now_.load(std::memory_order_acquire); }
    void sleep_until(TimeNs deadline) override {
        sleeps_.fetch_add(1, std::memory_order_relaxed);
        TimeNs cur = now_.load(std::memory_order_acquire);
        const TimeNs target = deadline + wake_latency_.load(std::memory_order_relaxed);
        while (cur < target && !now_.compare_exchange_weak(cur, target)) {
        }
    }
    void advance(TimeNs dt) { now_.fetch_add(dt, std::memory_order_acq_rel); }
    void set(TimeNs t) { now_.store(t, std::memory_order_release); }
    // Every later sleep wakes this much after its deadline.
    void set_wake_latency(TimeNs latency) { wake_latency_.store(latency); }
    uint64_t sleeps() const { return sleeps_.load(); }

  private:
    std::atomic<TimeNs> now_;
    std::atomic<TimeNs> wake_latency_{0};
    std::atomic<uint64_t> sleeps_{0};
};

}  // namespace suelo::hal
