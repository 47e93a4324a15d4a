#include <cstdint>
#include <thread>

#include "base/ring.h"
#include "tests/support/cmocka.h"

using suelo::SpscRing;

static void test_fifo_order_and_full(void**) {
    SpscRing<int, 4> ring;
    for (int i = 0; i < 4; ++i)
        assert_true(ring.push(i));
    assert_false(ring.push(99));  // full: refused and counted, nothing overwritten
    assert_int_equal(ring.dropped(), 1);
    assert_int_equal(ring.size(), 4);
    int v = -1;
    for (int i = 0; i < 4; ++i) {
        assert_true(ring.pop(v));
        assert_int_equal(v, i);
    }
    assert_false(ring.pop(v));
    assert_true(ring.empty());
}

static void test_wraps_around_many_times(void**) {
    SpscRing<uint32_t, 8> ring;
    uint32_t next_in = 0, next_out = 0;
    for (int round = 0; round < 1000; ++round) {
        const int n = 1 + round % 8;
        for (int i = 0; i < n; ++i)
            assert_true(ring.push(next_in++));
        for (int i = 0; i < n; ++i) {
            uint32_t v = 0;
            assert_true(ring.pop(v));
            assert_int_equal(v, next_out++);
        }
    }
    assert_int_equal(ring.pushed(), next_in);
    assert_int_equal(ring.dropped(), 0);
}

static void test_pop_latest_keeps_newest(void**) {
    SpscRing<int, 8> ring;
    int v = 0;
    assert_false(ring.pop_latest(v));
    for (int i = 1; i <= 5; ++i)
        ring.push(i * 10);
    assert_true(ring.pop_latest(v));
    assert_int_equal(v, 50);
    assert_true(ring.empty());
}

struct Sample {
    uint64_t seq;
    uint64_t check;  // derived from seq, to catch torn copies
};

// One producer, one consumer, a small ring so both sides keep hitting the
// full and empty edges. Every element must arrive exactly once, in order,
// intact; the producer retries when the ring is full, so nothing is lost.
static void test_two_thread_stress(void**) {
    constexpr uint64_t kCount = 400000;
    static SpscRing<Sample, 16> ring;
    std::thread producer([] {
        for (uint64_t i = 0; i < kCount; ++i) {
            const Sample s{i, i * 0x9E3779B97F4A7C15ull};
            while (!ring.push(s))
                std::this_thread::yield();
        }
    });
    uint64_t expected = 0;
    uint64_t bad = 0, seq_sum = 0, last = UINT64_MAX;
    while (expected < kCount) {
        Sample s{};
        if (!ring.pop(s)) {
            std::this_thread::yield();
            continue;
        }
        if (s.seq != expected || s.check != s.seq * 0x9E3779B97F4A7C15ull) ++bad;
        seq_sum += s.seq;
        last = s.seq;
        ++expected;
    }
    producer.join();
    assert_int_equal(bad, 0);
    // What arrived, not how often the loop ran: every sequence number once
    // (their sum), ending with the last one, and nothing after it.
    assert_true(seq_sum == kCount * (kCount - 1) / 2);
    assert_true(last == kCount - 1);
    Sample extra{};
    assert_false(ring.pop(extra));
    assert_true(ring.empty());
    // Refused pushes were retried, so drops only count the retries.
    assert_int_equal(ring.pushed(), kCount);
}

int main() {
    static_assert(std::atomic<uint64_t>::is_always_lock_free, "ring counters must be lock-free");
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fifo_order_and_full),
        cmocka_unit_test(test_wraps_around_many_times),
        cmocka_unit_test(test_pop_latest_keeps_newest),
        cmocka_unit_test(test_two_thread_stress),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
