// Timing statistics of one scheduler loop, updated by the loop's own thread
// and read at any time by others (telemetry, the exit summary). Fixed size,
// no allocation; counters are relaxed atomics, so a snapshot taken while the
// loop runs may mix two consecutive cycles, which is fine for monitoring.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>

#include "hal/clock.h"

namespace suelo {

// Histogram of non-negative durations in microseconds: exact below 128 us,
// then 64 sub-buckets per power of two (under 1.6 % error) up to ~17 min.
class DurationHistogram {
  public:
    static constexpr int kLinear = 128;
    static constexpr int kSub = 64;
    static constexpr int kOctaves = 24;
    static constexpr int kBins = kLinear + kOctaves * kSub;

    void add(int64_t us);
    uint64_t count() const { return count_.load(std::memory_order_relaxed); }
    // Smallest bin upper bound below which at least fraction q of the values
    // fall (0 when empty).
    int64_t quantile(double q) const;
    static int bin_of(int64_t us);
    static int64_t bin_upper(int bin);

  private:
    std::array<std::atomic<uint32_t>, kBins> bins_{};
    std::atomic<uint64_t> count_{0};
};

struct LoopSummary {
    uint64_t activations = 0;
    // Actual period between activations, ns.
    int64_t period_min = 0, period_mean = 0, period_max = 0;
    // Period jitter: actual minus nominal period, ns; p99 of its magnitude.
    int64_t jitter_min = 0, jitter_mean = 0, jitter_max = 0, jitter_p99 = 0;
    // Wake-up latency after the deadline, ns (periodic loops).
    int64_t latency_max = 0, latency_p99 = 0;
    // Task run time, ns.
    int64_t run_mean = 0, run_max = 0;
    uint64_t overruns = 0;          // runs longer than the loop's budget
    uint64_t missed_deadlines = 0;  // activations skipped because a run or wake-up was late
    double load = 0.0;              // run time / elapsed time
};

class LoopStats {
  public:
    explicit LoopStats(hal::TimeNs nominal_period, hal::TimeNs budget);

    void record_wake(hal::TimeNs deadline, hal::TimeNs woke);  // periodic loops
    void record_activation(hal::TimeNs at);                    // every activation
    void record_run(hal::TimeNs duration);
    void record_missed(uint64_t n) { missed_.fetch_add(n, std::memory_order_relaxed); }

    LoopSummary summary() const;
    hal::TimeNs nominal_period() const { return nominal_; }
    hal::TimeNs budget() const { return budget_; }

  private:
    const hal::TimeNs nominal_;
    const hal::TimeNs budget_;
    std::atomic<uint64_t> activations_{0};
    std::atomic<hal::TimeNs> first_{0}, last_{0};
    std::atomic<hal::TimeNs> period_min_{INT64_MAX}, period_max_{0};
    std::atomic<hal::TimeNs> jitter_min_{INT64_MAX}, jitter_max_{INT64_MIN};
    std::atomic<int64_t> jitter_sum_{0};
    std::atomic<hal::TimeNs> latency_max_{0};
    std::atomic<int64_t> run_sum_{0};
    std::atomic<hal::TimeNs> run_max_{0};
    std::atomic<uint64_t> runs_{0};
    std::atomic<uint64_t> overruns_{0};
    std::atomic<uint64_t> missed_{0};
    DurationHistogram jitter_hist_;
    DurationHistogram latency_hist_;
};

}  // namespace suelo
