#include <vector>

#include "firmware/runtime/scheduler.h"
#include "hal/emu/manual_clock.h"
#include "hal/linux/clock_linux.h"
#include "tests/support/cmocka.h"

using namespace suelo;
using hal::kNsPerMs;
using hal::kNsPerUs;
using hal::TimeNs;

namespace {

// Records when it ran; optionally burns fake time to simulate work.
struct RecordingTask : LoopTask {
    explicit RecordingTask(hal::ManualClock* c = nullptr) : clock(c) {}
    bool run(TimeNs deadline) override {
        deadlines.push_back(deadline);
        if (clock) {
            starts.push_back(clock->now());
            const size_t i = deadlines.size() - 1;
            if (i < work.size()) clock->advance(work[i]);
        }
        return true;
    }
    hal::ManualClock* clock;
    std::vector<TimeNs> work;  // fake run time per activation
    std::vector<TimeNs> deadlines;
    std::vector<TimeNs> starts;
};

LoopSpec periodic(const char* name, TimeNs period, TimeNs budget = 0) {
    LoopSpec s;
    s.name = name;
    s.kind = LoopKind::kPeriodic;
    s.period = period;
    s.budget = budget;
    return s;
}

}  // namespace

static void test_exact_periods_on_manual_clock(void**) {
    hal::ManualClock clock(1000 * kNsPerMs);
    RecordingTask task(&clock);
    Loop loop(periodic("imu", 10 * kNsPerMs), clock, task);
    loop.start_at(clock.now() + 10 * kNsPerMs);
    for (int i = 0; i < 100; ++i)
        loop.step();
    assert_int_equal(task.deadlines.size(), 100);
    for (size_t i = 0; i < task.deadlines.size(); ++i) {
        assert_int_equal(task.deadlines[i], 1000 * kNsPerMs + (TimeNs(i) + 1) * 10 * kNsPerMs);
        assert_int_equal(task.starts[i], task.deadlines[i]);
    }
    const LoopSummary s = loop.stats().summary();
    assert_int_equal(s.activations, 100);
    assert_int_equal(s.period_min, 10 * kNsPerMs);
    assert_int_equal(s.period_max, 10 * kNsPerMs);
    assert_int_equal(s.period_mean, 10 * kNsPerMs);
    assert_int_equal(s.jitter_min, 0);
    assert_int_equal(s.jitter_max, 0);
    assert_int_equal(s.jitter_p99, 0);
    assert_int_equal(s.overruns, 0);
    assert_int_equal(s.missed_deadlines, 0);
    assert_int_equal(clock.sleeps(), 100);
}

static void test_wake_latency_is_measured_not_accumulated(void**) {
    hal::ManualClock clock;
    clock.set_wake_latency(250 * kNsPerUs);
    RecordingTask task(&clock);
    Loop loop(periodic("imu", 10 * kNsPerMs), clock, task);
    loop.start_at(10 * kNsPerMs);
    for (int i = 0; i < 50; ++i)
        loop.step();
    // Absolute deadlines: a constant late wake-up does not shift the grid.
    assert_int_equal(task.deadlines.back(), 500 * kNsPerMs);
    assert_int_equal(task.starts.back(), 500 * kNsPerMs + 250 * kNsPerUs);
    const LoopSummary s = loop.stats().summary();
    assert_int_equal(s.latency_max, 250 * kNsPerUs);
    // p99 comes from the histogram: the upper bound of 250 us's bin.
    assert_int_equal(s.latency_p99, 251 * kNsPerUs);
    assert_int_equal(s.jitter_max, 0);
    assert_int_equal(s.missed_deadlines, 0);
}

static void test_overrun_and_missed_deadline_accounting(void**) {
    hal::ManualClock clock;
    RecordingTask task(&clock);
    // Cycle 0: 2 ms (fine); 1: 7 ms (over the 5 ms budget, but before the next
    // deadline); 2: 25 ms (overrun, deadlines at 40 and 50 ms missed); 3+: 1 ms.
    task.work = {2 * kNsPerMs, 7 * kNsPerMs, 25 * kNsPerMs, kNsPerMs, kNsPerMs, kNsPerMs};
    Loop loop(periodic("vo", 10 * kNsPerMs, 5 * kNsPerMs), clock, task);
    loop.start_at(10 * kNsPerMs);
    for (int i = 0; i < 6; ++i)
        loop.step();
    const std::vector<TimeNs> expect = {10, 20, 30, 60, 70, 80};
    assert_int_equal(task.deadlines.size(), expect.size());
    for (size_t i = 0; i < expect.size(); ++i)
        assert_int_equal(task.deadlines[i], expect[i] * kNsPerMs);
    const LoopSummary s = loop.stats().summary();
    assert_int_equal(s.overruns, 2);
    assert_int_equal(s.missed_deadlines, 2);
    assert_int_equal(s.run_max, 25 * kNsPerMs);
    assert_int_equal(s.period_max, 30 * kNsPerMs);
    assert_int_equal(s.jitter_max, 20 * kNsPerMs);
    assert_int_equal(s.jitter_min, 0);
    assert_int_equal(loop.next_deadline(), 90 * kNsPerMs);
}

static void test_inline_scheduler_runs_in_deadline_order(void**) {
    hal::ManualClock clock;
    std::vector<char> order;
    struct Tagged : LoopTask {
        Tagged(std::vector<char>& o, char t) : out(o), tag(t) {}
        bool run(TimeNs) override {
            out.push_back(tag);
            return true;
        }
        std::vector<char>& out;
        char tag;
    };
    Tagged imu(order, 'i'), tick(order, 't');
    Scheduler sched(clock);
    sched.add(periodic("imu", 10 * kNsPerMs), imu);
    sched.add(periodic("integrator", 100 * kNsPerMs), tick);
    sched.run_until(1000 * kNsPerMs);
    assert_int_equal(clock.now(), 1000 * kNsPerMs);
    size_t n_imu = 0, n_tick = 0;
    for (char c : order)
        (c == 'i' ? n_imu : n_tick)++;
    assert_int_equal(n_imu, 100);
    assert_int_equal(n_tick, 10);
    // At 100 ms both are due: the loop added first runs first; the 10th IMU
    // sample precedes the first integrator tick.
    assert_int_equal(order[9], 'i');
    assert_int_equal(order[10], 't');
    assert_int_equal(sched.loops()[0]->stats().summary().jitter_max, 0);
}

static void test_event_loop_counts_only_events(void**) {
    hal::ManualClock clock;
    struct Frames : LoopTask {
        explicit Frames(hal::ManualClock& c) : clock(c) {}
        bool run(TimeNs) override {
            // A frame every third poll, 11 ms apart.
            if (++polls % 3 != 0) return false;
            clock.advance(11 * kNsPerMs);
            return true;
        }
        hal::ManualClock& clock;
        int polls = 0;
    } frames(clock);
    LoopSpec spec;
    spec.name = "frame";
    spec.kind = LoopKind::kEvent;
    spec.period = 11 * kNsPerMs;
    Loop loop(spec, clock, frames);
    loop.start_at(0);
    for (int i = 0; i < 30; ++i)
        loop.poll_event(0);
    const LoopSummary s = loop.stats().summary();
    assert_int_equal(s.activations, 10);
    assert_int_equal(s.period_mean, 11 * kNsPerMs);
    assert_int_equal(s.run_max, 11 * kNsPerMs);
}

static void test_event_loop_wait_is_not_run_time(void**) {
    hal::ManualClock clock;
    // Waits 10 ms for its frame (as a camera's poll does), then works 2 ms.
    struct Camera : LoopTask {
        explicit Camera(hal::ManualClock& c) : clock(c) {}
        bool run(TimeNs) override {
            clock.advance(10 * kNsPerMs);
            arrived = clock.now();
            clock.advance(2 * kNsPerMs);
            return true;
        }
        TimeNs event_time() const override { return arrived; }
        hal::ManualClock& clock;
        TimeNs arrived = 0;
    } cam(clock);
    LoopSpec spec;
    spec.name = "frame";
    spec.kind = LoopKind::kEvent;
    spec.period = 11 * kNsPerMs;
    Loop loop(spec, clock, cam);
    loop.start_at(0);
    for (int i = 0; i < 20; ++i)
        loop.poll_event(11 * kNsPerMs);
    const LoopSummary s = loop.stats().summary();
    assert_int_equal(s.activations, 20);
    assert_int_equal(s.run_max, 2 * kNsPerMs);  // not 12: the 10 ms wait was idle
    assert_int_equal(s.overruns, 0);
    assert_int_equal(s.period_mean, 12 * kNsPerMs);  // measured between the arrivals
}

static void test_threads_start_and_stop_on_real_clock(void**) {
    hal::LinuxClock clock;
    struct Counter : LoopTask {
        bool run(TimeNs) override {
            runs.fetch_add(1);
            return true;
        }
        std::atomic<int> runs{0};
    } fast, slow;
    Scheduler sched(clock);
    sched.add(periodic("fast", 2 * kNsPerMs), fast);
    sched.add(periodic("slow", 5 * kNsPerMs), slow);
    assert_int_equal(sched.start(false), 0);
    assert_int_equal(sched.start(false), -EBUSY);
    clock.sleep_until(clock.now() + 60 * kNsPerMs);
    sched.stop();
    assert_false(sched.running());
    const int f = fast.runs.load(), s = slow.runs.load();
    assert_true(f > 0);
    assert_true(s > 0);
    // Once stopped, nothing runs any more.
    clock.sleep_until(clock.now() + 20 * kNsPerMs);
    assert_int_equal(fast.runs.load(), f);
    assert_int_equal(sched.loops()[0]->stats().summary().activations, static_cast<uint64_t>(f));
}

static void test_histogram_bins_and_quantiles(void**) {
    DurationHistogram h;
    assert_int_equal(DurationHistogram::bin_of(0), 0);
    assert_int_equal(DurationHistogram::bin_of(127), 127);
    assert_int_equal(DurationHistogram::bin_of(128), 128);
    assert_int_equal(DurationHistogram::bin_upper(128), 129);  // 128..129 share a bin
    // Every value lies inside its bin's bounds, with under 1.6 % error.
    for (int64_t v : {1, 100, 128, 1000, 12345, 999999, 60000000}) {
        const int64_t up = DurationHistogram::bin_upper(DurationHistogram::bin_of(v));
        assert_true(up >= v);
        assert_true(up - v <= v / 64 + 1);
    }
    for (int i = 0; i < 990; ++i)
        h.add(10);
    for (int i = 0; i < 10; ++i)
        h.add(5000);
    assert_int_equal(h.quantile(0.99), 10);
    assert_true(h.quantile(0.999) >= 5000);
    assert_true(h.quantile(0.999) <= 5000 + 5000 / 64 + 1);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_exact_periods_on_manual_clock),
        cmocka_unit_test(test_wake_latency_is_measured_not_accumulated),
        cmocka_unit_test(test_overrun_and_missed_deadline_accounting),
        cmocka_unit_test(test_inline_scheduler_runs_in_deadline_order),
        cmocka_unit_test(test_event_loop_counts_only_events),
        cmocka_unit_test(test_event_loop_wait_is_not_run_time),
        cmocka_unit_test(test_threads_start_and_stop_on_real_clock),
        cmocka_unit_test(test_histogram_bins_and_quantiles),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
