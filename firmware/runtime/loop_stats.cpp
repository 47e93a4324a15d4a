#include "firmware/runtime/loop_stats.h"

#include <cstdlib>

namespace suelo {
namespace {

void store_min(std::atomic<int64_t>& a, int64_t v) {
    if (v < a.load(std::memory_order_relaxed)) a.store(v, std::memory_order_relaxed);
}
void store_max(std::atomic<int64_t>& a, int64_t v) {
    if (v > a.load(std::memory_order_relaxed)) a.store(v, std::memory_order_relaxed);
}
int64_t ns_to_us(int64_t ns) {
    return ns / hal::kNsPerUs;
}

}  // namespace

int DurationHistogram::bin_of(int64_t us) {
    if (us < 0) us = 0;
    if (us < kLinear) return static_cast<int>(us);
    int octave = 63 - __builtin_clzll(static_cast<unsigned long long>(us));  // >= 7
    const int shift = octave - 6;                                            // keep 7 bits
    const int sub = static_cast<int>(us >> shift) - kSub;                    // 0..63
    const int bin = kLinear + (octave - 7) * kSub + sub;
    return bin < kBins ? bin : kBins - 1;
}

int64_t DurationHistogram::bin_upper(int bin) {
    if (bin < kLinear) return bin;
    const int octave = (bin - kLinear) / kSub + 7;
    const int sub = (bin - kLinear) % kSub + kSub;
    const int shift = octave - 6;
    return ((static_cast<int64_t>(sub) + 1) << shift) - 1;
}

void DurationHistogram::add(int64_t us) {
    bins_[static_cast<size_t>(bin_of(us))].fetch_add(1, std::memory_order_relaxed);
    count_.fetch_add(1, std::memory_order_relaxed);
}

int64_t DurationHistogram::quantile(double q) const {
    const uint64_t total = count();
    if (total == 0) return 0;
    const double target = q * static_cast<double>(total);
    uint64_t seen = 0;
    for (int b = 0; b < kBins; ++b) {
        seen += bins_[static_cast<size_t>(b)].load(std::memory_order_relaxed);
        if (static_cast<double>(seen) >= target) return bin_upper(b);
    }
    return bin_upper(kBins - 1);
}

LoopStats::LoopStats(hal::TimeNs nominal_period, hal::TimeNs budget)
    : nominal_(nominal_period), budget_(budget) {}

void LoopStats::record_wake(hal::TimeNs deadline, hal::TimeNs woke) {
    const hal::TimeNs late = woke > deadline ? woke - deadline : 0;
    store_max(latency_max_, late);
    latency_hist_.add(ns_to_us(late));
}

void LoopStats::record_activation(hal::TimeNs at) {
    const uint64_t n = activations_.fetch_add(1, std::memory_order_relaxed);
    if (n == 0) {
        first_.store(at, std::memory_order_relaxed);
    } else {
        const hal::TimeNs period = at - last_.load(std::memory_order_relaxed);
        store_min(period_min_, period);
        store_max(period_max_, period);
        const int64_t jitter = period - nominal_;
        store_min(jitter_min_, jitter);
        store_max(jitter_max_, jitter);
        jitter_sum_.fetch_add(jitter, std::memory_order_relaxed);
        jitter_hist_.add(ns_to_us(std::llabs(jitter)));
    }
    last_.store(at, std::memory_order_relaxed);
}

void LoopStats::record_run(hal::TimeNs duration) {
    runs_.fetch_add(1, std::memory_order_relaxed);
    run_sum_.fetch_add(duration, std::memory_order_relaxed);
    store_max(run_max_, duration);
    if (budget_ > 0 && duration > budget_) overruns_.fetch_add(1, std::memory_order_relaxed);
}

LoopSummary LoopStats::summary() const {
    LoopSummary s;
    s.activations = activations_.load(std::memory_order_relaxed);
    const uint64_t periods = s.activations > 1 ? s.activations - 1 : 0;
    const hal::TimeNs span = last_.load() - first_.load();
    if (periods > 0) {
        s.period_min = period_min_.load();
        s.period_max = period_max_.load();
        s.period_mean = span / static_cast<int64_t>(periods);
        s.jitter_min = jitter_min_.load();
        s.jitter_max = jitter_max_.load();
        s.jitter_mean = jitter_sum_.load() / static_cast<int64_t>(periods);
        s.jitter_p99 = jitter_hist_.quantile(0.99) * hal::kNsPerUs;
    }
    s.latency_max = latency_max_.load();
    s.latency_p99 = latency_hist_.quantile(0.99) * hal::kNsPerUs;
    const uint64_t runs = runs_.load();
    if (runs > 0) s.run_mean = run_sum_.load() / static_cast<int64_t>(runs);
    s.run_max = run_max_.load();
    s.overruns = overruns_.load();
    s.missed_deadlines = missed_.load();
    const hal::TimeNs elapsed = periods > 0 ? span + s.period_mean : 0;
    if (elapsed > 0) s.load = static_cast<double>(run_sum_.load()) / static_cast<double>(elapsed);
    return s;
}

}  // namespace suelo
