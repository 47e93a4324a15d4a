// The fake backends themselves: the emulators other tests rely on must
// behave like the things they stand for.
#include <cerrno>

#include "hal/emu/manual_clock.h"
#include "hal/fake/byte_pipe.h"
#include "hal/fake/fake_outputs.h"
#include "hal/fake/loopback_datagram.h"
#include "tests/support/cmocka.h"

using namespace suelo::hal;

static void test_manual_clock(void**) {
    ManualClock clock(100);
    clock.sleep_until(50);  // in the past: no change
    assert_int_equal(clock.now(), 100);
    clock.sleep_until(1000);
    assert_int_equal(clock.now(), 1000);
    clock.advance(5);
    assert_int_equal(clock.now(), 1005);
    clock.set_wake_latency(7);
    clock.sleep_until(2000);
    assert_int_equal(clock.now(), 2007);
    assert_int_equal(clock.sleeps(), 3);
}

static void test_byte_pipe_is_bounded_and_ordered(void**) {
    BytePipe pipe(8);
    const uint8_t msg[12] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};
    assert_int_equal(pipe.a().write(msg, sizeof msg), 8);  // short write when full
    uint8_t buf[16];
    assert_int_equal(pipe.b().read(buf, 5), 5);
    assert_memory_equal(buf, msg, 5);
    assert_int_equal(pipe.b().read(buf, 16), 3);
    assert_int_equal(buf[2], 8);
    assert_int_equal(pipe.b().read(buf, 16), 0);
    pipe.fail_next_write_b(-EIO);
    assert_int_equal(pipe.b().write(msg, 1), -EIO);
    assert_int_equal(pipe.b().write(msg, 1), 1);
    assert_int_equal(pipe.a().read(buf, 4), 1);
}

static void test_loopback_link(void**) {
    LoopbackLink link(2);
    const uint8_t d1[] = {1, 2, 3};
    assert_int_equal(link.a().send(d1, 3), 3);
    assert_int_equal(link.a().send(d1, 2), 2);
    assert_int_equal(link.a().send(d1, 1), -EAGAIN);  // queue full
    uint8_t buf[8];
    Endpoint from;
    assert_int_equal(link.b().receive(buf, sizeof buf, &from), 3);
    assert_int_equal(from.port, 14550);
    assert_int_equal(link.b().receive(buf, sizeof buf, &from), 2);
    assert_int_equal(link.b().receive(buf, sizeof buf, &from), -EAGAIN);  // nothing waiting
    assert_int_equal(link.a().send(d1, 0), 0);  // an empty datagram is a datagram
    assert_int_equal(link.b().receive(buf, sizeof buf, &from), 0);
    assert_int_equal(link.b().receive(buf, sizeof buf, &from), -EAGAIN);
    link.drop_next();
    assert_int_equal(link.b().send(d1, 3), 3);  // lost on the wire
    assert_int_equal(link.a().receive(buf, sizeof buf, &from), -EAGAIN);
}

static void test_fake_outputs(void**) {
    ManualClock clock;
    FakeGpioOutput in1(&clock);
    assert_int_equal(in1.set(false), 0);
    clock.advance(10);
    assert_int_equal(in1.set(true), 0);
    assert_int_equal(in1.set(true), 0);  // no edge
    assert_int_equal(in1.history().size(), 2);
    assert_int_equal(in1.history()[1].t, 10);
    in1.fail_with(-EIO);
    assert_int_equal(in1.set(false), -EIO);
    assert_true(in1.high());
    FakePwm ena;
    assert_int_equal(ena.enable(true), -EINVAL);
    assert_int_equal(ena.set_period_ns(1000), 0);
    assert_int_equal(ena.set_duty_ns(1001), -EINVAL);
    assert_int_equal(ena.set_duty_ns(250), 0);
    assert_true(ena.duty_fraction() == 0.25);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_manual_clock),
        cmocka_unit_test(test_byte_pipe_is_bounded_and_ordered),
        cmocka_unit_test(test_loopback_link),
        cmocka_unit_test(test_fake_outputs),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
