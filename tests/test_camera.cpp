// The V4L2 capture backend against an emulated UVC device at the syscall
// boundary (format negotiation, the buffer queue, faults, unplug), and the
// camera watchdog that closes and reopens it with back-off.
#include <linux/videodev2.h>

#include <cerrno>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "drivers/camera_watchdog.h"
#include "hal/emu/manual_clock.h"
#include "hal/fake/fake_sys.h"
#include "hal/fake/fake_v4l2.h"
#include "hal/linux/v4l2_camera.h"
#include "tests/support/cmocka.h"

using namespace suelo;
using namespace suelo::hal;

namespace {

const char* kDev = "/dev/video0";

struct Rig {
    explicit Rig(FakeV4l2Device::Options o = {}) : dev(std::make_shared<FakeV4l2Device>(o)) {
        sys.add(kDev, dev);
    }
    V4l2Camera camera(V4l2Settings s = {}) {
        s.device = kDev;
        return V4l2Camera(sys, s, clock);
    }
    ManualClock clock{hal::kNsPerSec};
    FakeSys sys;
    std::shared_ptr<FakeV4l2Device> dev;
};

std::vector<uint8_t> payload(uint8_t seed, size_t n = 1000) {
    std::vector<uint8_t> p(n);
    for (size_t i = 0; i < n; ++i)
        p[i] = static_cast<uint8_t>(seed + i * 7);
    return p;
}

}  // namespace

static void test_negotiates_mjpeg_90fps_manual_exposure(void**) {
    Rig rig;
    V4l2Settings s;
    s.device = kDev;
    s.exposure_us = 2000;
    s.gain = 12;
    V4l2Camera cam(rig.sys, s, rig.clock);
    assert_int_equal(cam.start(), 0);
    assert_true(cam.format() == PixelFormat::kMjpeg);
    assert_int_equal(rig.dev->pixelformat(), V4L2_PIX_FMT_MJPEG);
    assert_int_equal(cam.frame_rate(), 90);
    assert_int_equal(rig.dev->fps(), 90);
    assert_int_equal(cam.buffer_count(), 6);
    assert_int_equal(rig.dev->buffer_count(), 6);
    assert_int_equal(rig.dev->queued(), 6);  // every buffer handed to the driver
    assert_true(rig.dev->streaming());
    assert_int_equal(rig.sys.mappings(), 6);
    const auto& c = rig.dev->controls();
    assert_int_equal(c.at(V4L2_CID_EXPOSURE_AUTO), V4L2_EXPOSURE_MANUAL);
    assert_int_equal(c.at(V4L2_CID_EXPOSURE_ABSOLUTE), 20);  // 100 us units
    assert_int_equal(c.at(V4L2_CID_GAIN), 12);
    assert_int_equal(cam.stats().opens, 1);
    // stop() gives everything back; start() again works.
    assert_int_equal(cam.stop(), 0);
    assert_int_equal(rig.sys.open_fds(), 0);
    assert_int_equal(rig.sys.mappings(), 0);
    assert_false(rig.dev->streaming());
    assert_int_equal(cam.start(), 0);
    assert_int_equal(cam.stats().opens, 2);
}

// A driver whose buffers are not stamped on CLOCK_MONOTONIC (UNKNOWN: old
// drivers use CLOCK_REALTIME, hours away from the IMU's clock; COPY): the
// kernel's stamp used to be taken as it was. Now the frame is stamped with
// the monotonic clock at dequeue, once warned, and counted.
static void test_a_non_monotonic_timestamp_is_replaced_at_dequeue(void**) {
    for (const uint32_t clock_flags :
         {uint32_t{V4L2_BUF_FLAG_TIMESTAMP_UNKNOWN}, uint32_t{V4L2_BUF_FLAG_TIMESTAMP_COPY}}) {
        FakeV4l2Device::Options o;
        o.timestamp_flags = clock_flags | V4L2_BUF_FLAG_TSTAMP_SRC_EOF;
        Rig rig(o);
        V4l2Camera cam = rig.camera();
        assert_int_equal(cam.start(), 0);
        const auto a = payload(1);
        const TimeNs realtime = 1781481600LL * kNsPerSec;  // 2026, as CLOCK_REALTIME reads
        rig.clock.set(7 * kNsPerSec + 250);
        rig.dev->deliver(a.data(), a.size(), realtime);
        rig.dev->deliver(a.data(), a.size(), realtime + 11 * kNsPerMs);
        Frame f;
        assert_int_equal(cam.dequeue(f, 0), 0);
        assert_int_equal(f.timestamp, 7 * kNsPerSec + 250);
        assert_int_equal(cam.requeue(f), 0);
        rig.clock.advance(3 * kNsPerMs);
        assert_int_equal(cam.dequeue(f, 0), 0);
        assert_int_equal(f.timestamp, 7 * kNsPerSec + 250 + 3 * kNsPerMs);
        assert_int_equal(cam.stats().restamped, 2);
        assert_int_equal(cam.stats().frames, 2);
    }
    // Monotonic (and either source) is taken as the kernel gave it.
    FakeV4l2Device::Options o;
    o.timestamp_flags = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | V4L2_BUF_FLAG_TSTAMP_SRC_EOF;
    Rig rig(o);
    V4l2Camera cam = rig.camera();
    assert_int_equal(cam.start(), 0);
    const auto a = payload(1);
    rig.dev->deliver(a.data(), a.size(), 5 * kNsPerSec + 123456789);
    Frame f;
    assert_int_equal(cam.dequeue(f, 0), 0);
    assert_int_equal(f.timestamp, 5 * kNsPerSec + 123456000);
    assert_int_equal(cam.stats().restamped, 0);
}

static void test_frames_carry_data_timestamp_sequence(void**) {
    Rig rig;
    V4l2Camera cam = rig.camera();
    assert_int_equal(cam.start(), 0);
    Frame f;
    assert_int_equal(cam.dequeue(f, 0), -EAGAIN);  // nothing captured yet
    const auto a = payload(1), b = payload(2, 3000);
    rig.dev->deliver(a.data(), a.size(), 5 * kNsPerSec + 123456789);
    rig.dev->deliver(b.data(), b.size(), 5 * kNsPerSec + 134567890);
    assert_int_equal(cam.dequeue(f, 10 * kNsPerMs), 0);
    assert_int_equal(f.bytes, a.size());
    assert_memory_equal(f.data, a.data(), a.size());
    assert_true(f.format == PixelFormat::kMjpeg);
    assert_int_equal(f.width, 640);
    assert_int_equal(f.height, 480);
    assert_int_equal(f.timestamp, 5 * kNsPerSec + 123456000);  // the kernel's microseconds
    assert_int_equal(f.sequence, 0);
    Frame g;
    assert_int_equal(cam.dequeue(g, 0), 0);  // the first is still lent out
    assert_int_equal(g.bytes, b.size());
    assert_int_equal(g.sequence, 1);
    assert_int_not_equal(g.buffer_index, f.buffer_index);
    assert_int_equal(rig.dev->queued(), 4);
    assert_int_equal(cam.requeue(f), 0);
    assert_int_equal(cam.requeue(f), -EBUSY);  // given back twice
    Frame bogus;
    bogus.buffer_index = 9;
    assert_int_equal(cam.requeue(bogus), -EINVAL);
    assert_int_equal(cam.requeue(g), 0);
    assert_int_equal(rig.dev->queued(), 6);
    assert_int_equal(cam.stats().frames, 2);
    assert_int_equal(cam.stats().dropped, 0);
}

static void test_sequence_gaps_count_as_drops(void**) {
    Rig rig;
    V4l2Camera cam = rig.camera();
    assert_int_equal(cam.start(), 0);
    const auto p = payload(3);
    // Eight frames while the firmware holds none back: six buffers fill,
    // two frames find no buffer and are lost in the driver.
    for (int i = 0; i < 8; ++i)
        rig.dev->deliver(p.data(), p.size(), (i + 1) * 11 * kNsPerMs);
    assert_int_equal(rig.dev->dropped(), 2);
    Frame f;
    for (int i = 0; i < 6; ++i) {
        assert_int_equal(cam.dequeue(f, 0), 0);
        assert_int_equal(f.sequence, i);
        assert_int_equal(cam.requeue(f), 0);
    }
    rig.dev->deliver(p.data(), p.size(), 100 * kNsPerMs);  // sequence 8
    assert_int_equal(cam.dequeue(f, 0), 0);
    assert_int_equal(f.sequence, 8);
    assert_int_equal(cam.stats().dropped, 2);
}

// Found by the kernel test (issue 26): vivid hands out two buffers with one
// sequence number; the unsigned gap once counted that as 2^32 - 1 drops.
static void test_a_repeated_sequence_number_is_no_drop(void**) {
    Rig rig;
    V4l2Camera cam = rig.camera();
    assert_int_equal(cam.start(), 0);
    const auto p = payload(4);
    rig.dev->deliver(p.data(), p.size(), 11 * kNsPerMs);  // sequence 0
    rig.dev->repeat_sequence();
    rig.dev->deliver(p.data(), p.size(), 22 * kNsPerMs);  // 0 again
    rig.dev->deliver(p.data(), p.size(), 33 * kNsPerMs);  // 1
    Frame f;
    const uint32_t want[3] = {0, 0, 1};
    for (uint32_t w : want) {
        assert_int_equal(cam.dequeue(f, 0), 0);
        assert_int_equal(f.sequence, w);
        assert_int_equal(cam.requeue(f), 0);
    }
    assert_int_equal(cam.stats().dropped, 0);
    assert_int_equal(cam.stats().repeated, 1);
}

static void test_error_buffers_are_requeued_and_counted(void**) {
    Rig rig;
    V4l2Camera cam = rig.camera();
    assert_int_equal(cam.start(), 0);
    const auto p = payload(4);
    rig.dev->deliver(p.data(), p.size(), kNsPerMs, /*error_flag=*/true);
    rig.dev->deliver(p.data(), 0, 2 * kNsPerMs);  // empty payload
    rig.dev->deliver(p.data(), p.size(), 3 * kNsPerMs);
    Frame f;
    assert_int_equal(cam.dequeue(f, 0), 0);
    assert_int_equal(f.sequence, 2);  // the two bad ones were skipped
    assert_int_equal(cam.stats().error_buffers, 2);
    assert_int_equal(rig.dev->queued(), 5);  // and given back to the driver
    // An error buffer alone: nothing to hand out.
    rig.dev->deliver(p.data(), p.size(), 4 * kNsPerMs, true);
    Frame g;
    assert_int_equal(cam.dequeue(g, 0), -EAGAIN);
    assert_int_equal(cam.stats().error_buffers, 3);
}

static void test_io_errors_are_reported(void**) {
    Rig rig;
    V4l2Camera cam = rig.camera();
    assert_int_equal(cam.start(), 0);
    const auto p = payload(5);
    rig.dev->deliver(p.data(), p.size(), kNsPerMs);
    // poll says ready but DQBUF finds nothing (EAGAIN on a non-blocking fd):
    // one more look, then "no frame", not an error.
    rig.dev->fail_next(VIDIOC_DQBUF, 2, -EAGAIN);
    Frame f;
    assert_int_equal(cam.dequeue(f, 10 * kNsPerMs), -EAGAIN);
    assert_int_equal(cam.stats().io_errors, 0);
    rig.dev->fail_next(VIDIOC_DQBUF, 1, -EIO);
    assert_int_equal(cam.dequeue(f, 0), -EIO);
    assert_non_null(std::strstr(cam.last_error(), "VIDIOC_DQBUF"));
    assert_int_equal(cam.stats().io_errors, 1);
    assert_int_equal(cam.dequeue(f, 0), 0);  // the frame is still there
    rig.dev->fail_next(VIDIOC_QBUF, 1, -EIO);
    assert_int_equal(cam.requeue(f), -EIO);
    assert_int_equal(cam.requeue(f), 0);
    // Unplugged: poll says POLLERR, the backend says ENODEV.
    rig.dev->unplug();
    assert_int_equal(cam.dequeue(f, 0), -ENODEV);
    assert_int_equal(cam.stop(), 0);
    assert_int_equal(rig.sys.open_fds(), 0);
    assert_int_equal(rig.sys.mappings(), 0);
}

static void test_format_fallbacks(void**) {
    {
        FakeV4l2Device::Options o;
        o.formats = {V4L2_PIX_FMT_YUYV, V4L2_PIX_FMT_GREY};
        Rig rig(o);
        V4l2Camera cam = rig.camera();
        assert_int_equal(cam.start(), 0);
        assert_true(cam.format() == PixelFormat::kGrey8);  // GREY before YUYV
    }
    {
        FakeV4l2Device::Options o;
        o.formats = {V4L2_PIX_FMT_YUYV};
        o.can_set_fps = false;
        Rig rig(o);
        V4l2Camera cam = rig.camera();
        assert_int_equal(cam.start(), 0);
        assert_true(cam.format() == PixelFormat::kYuyv);
        assert_int_equal(cam.frame_rate(), 30);  // what the device runs at
        const auto p = payload(6, 640 * 480 * 2);
        rig.dev->deliver(p.data(), p.size(), kNsPerMs);
        Frame f;
        assert_int_equal(cam.dequeue(f, 0), 0);
        assert_int_equal(f.stride, 1280);
        assert_int_equal(f.bytes, 640 * 480 * 2);
    }
    {
        // Only a smaller MJPEG mode: refused, and the message says what was offered.
        FakeV4l2Device::Options o;
        o.formats = {V4L2_PIX_FMT_MJPEG};
        o.max_width = 320;
        o.max_height = 240;
        Rig rig(o);
        V4l2Camera cam = rig.camera();
        assert_int_equal(cam.start(), -EINVAL);
        assert_non_null(std::strstr(cam.last_error(), "MJPG->320x240"));
        assert_int_equal(rig.sys.open_fds(), 0);
    }
    {
        FakeV4l2Device::Options o;
        o.formats = {V4L2_PIX_FMT_H264};
        Rig rig(o);
        V4l2Camera cam = rig.camera();
        assert_int_equal(cam.start(), -EINVAL);
        assert_non_null(std::strstr(cam.last_error(), "no MJPG, GREY or YUYV"));
    }
}

static void test_start_failures_release_everything(void**) {
    {
        Rig rig;
        V4l2Settings s;
        s.device = "/dev/video7";
        V4l2Camera cam(rig.sys, s, rig.clock);
        assert_int_equal(cam.start(), -ENOENT);
        assert_non_null(std::strstr(cam.last_error(), "/dev/video7: open"));
        Frame f;
        assert_int_equal(cam.dequeue(f, 0), -ENODEV);
    }
    {
        FakeV4l2Device::Options o;
        o.streaming_cap = false;
        Rig rig(o);
        V4l2Camera cam = rig.camera();
        assert_int_equal(cam.start(), -ENODEV);
        assert_non_null(std::strstr(cam.last_error(), "not a streaming capture device"));
        assert_int_equal(rig.sys.open_fds(), 0);
    }
    {
        FakeV4l2Device::Options o;
        o.max_buffers = 2;
        Rig rig(o);
        V4l2Camera cam = rig.camera();
        assert_int_equal(cam.start(), -ENOMEM);
        assert_non_null(std::strstr(cam.last_error(), "granted 2 buffers"));
        assert_int_equal(rig.sys.open_fds(), 0);
        assert_int_equal(rig.sys.mappings(), 0);
    }
    {
        Rig rig;
        rig.dev->fail_next(VIDIOC_STREAMON, 1, -ENOSPC);  // USB bandwidth
        V4l2Camera cam = rig.camera();
        assert_int_equal(cam.start(), -ENOSPC);
        assert_non_null(std::strstr(cam.last_error(), "VIDIOC_STREAMON"));
        assert_int_equal(rig.sys.open_fds(), 0);
        assert_int_equal(rig.sys.mappings(), 0);
        assert_int_equal(cam.start(), 0);  // the next attempt goes through
    }
    {
        // A control the device lacks is a warning, not a failure.
        FakeV4l2Device::Options o;
        o.controls = {V4L2_CID_EXPOSURE_AUTO};
        Rig rig(o);
        V4l2Camera cam = rig.camera();
        assert_int_equal(cam.start(), 0);
        assert_int_equal(rig.dev->controls().size(), 1);
    }
}

static void test_watchdog_reopens_after_unplug_with_backoff(void**) {
    Rig rig;
    ManualClock clock(kNsPerSec);
    V4l2Camera cam = rig.camera();
    drivers::CameraWatchdog wd(cam, clock);
    assert_int_equal(wd.start(), 0);
    const auto p = payload(7);
    rig.dev->deliver(p.data(), p.size(), clock.now());
    Frame f;
    assert_int_equal(wd.dequeue(f, 0), 0);
    assert_int_equal(wd.requeue(f), 0);
    assert_true(wd.health().healthy);

    // Unplug: the device is closed at once, the loop sees "no frame".
    rig.dev->unplug();
    assert_int_equal(wd.dequeue(f, 0), -EAGAIN);
    drivers::CameraHealth h = wd.health();
    assert_false(h.healthy);
    assert_int_equal(h.device_errors, 1);
    assert_int_equal(rig.sys.open_fds(), 0);
    rig.sys.remove(kDev);

    // While it is gone: reopen attempts 100, 200, 400 ms apart. Each dequeue
    // waits out its timeout on the clock, as a camera would.
    std::vector<TimeNs> attempts;
    const TimeNs t0 = clock.now();
    uint64_t failures = wd.health().open_failures;
    while (clock.now() < t0 + 1000 * kNsPerMs) {
        assert_int_equal(wd.dequeue(f, 20 * kNsPerMs), -EAGAIN);
        if (wd.health().open_failures != failures) {
            failures = wd.health().open_failures;
            attempts.push_back(clock.now() - t0);
        }
    }
    assert_int_equal(attempts.size(), 3);
    assert_in_range(attempts[0], 100 * kNsPerMs, 120 * kNsPerMs);
    assert_in_range(attempts[1] - attempts[0], 200 * kNsPerMs, 220 * kNsPerMs);
    assert_in_range(attempts[2] - attempts[1], 400 * kNsPerMs, 420 * kNsPerMs);

    // Plugged back in: the next attempt opens it, frames flow, healthy again.
    auto dev2 = std::make_shared<FakeV4l2Device>();
    rig.sys.add(kDev, dev2);
    while (!dev2->streaming())
        assert_int_equal(wd.dequeue(f, 20 * kNsPerMs), -EAGAIN);
    assert_int_equal(wd.health().reopens, 1);
    dev2->deliver(p.data(), p.size(), clock.now());
    assert_int_equal(wd.dequeue(f, 0), 0);
    assert_true(wd.health().healthy);
    assert_memory_equal(f.data, p.data(), p.size());
    assert_int_equal(wd.requeue(f), 0);
    assert_int_equal(wd.stop(), 0);
    assert_int_equal(rig.sys.open_fds(), 0);
}

static void test_watchdog_closes_a_silent_camera(void**) {
    Rig rig;
    ManualClock clock(kNsPerSec);
    V4l2Camera cam = rig.camera();
    drivers::CameraWatchdog wd(cam, clock);
    assert_int_equal(wd.start(), 0);
    const auto p = payload(8);
    Frame f;
    rig.dev->deliver(p.data(), p.size(), clock.now());
    assert_int_equal(wd.dequeue(f, 0), 0);
    assert_int_equal(wd.requeue(f), 0);
    // 490 ms of silence is tolerated...
    clock.advance(490 * kNsPerMs);
    assert_int_equal(wd.dequeue(f, 0), -EAGAIN);
    assert_true(rig.dev->streaming());
    assert_int_equal(wd.health().timeouts, 0);
    // ...500 ms is not: closed, and reopened after the back-off.
    clock.advance(10 * kNsPerMs);
    assert_int_equal(wd.dequeue(f, 0), -EAGAIN);
    assert_int_equal(wd.health().timeouts, 1);
    assert_false(wd.health().healthy);
    assert_false(rig.dev->streaming());
    clock.advance(100 * kNsPerMs);
    assert_int_equal(wd.dequeue(f, 0), -EAGAIN);
    assert_true(rig.dev->streaming());
    assert_int_equal(wd.health().reopens, 1);
    rig.dev->deliver(p.data(), p.size(), clock.now());
    assert_int_equal(wd.dequeue(f, 0), 0);
    assert_true(wd.health().healthy);
}

static void test_watchdog_start_failure_keeps_retrying(void**) {
    Rig rig;
    rig.sys.fail_open(kDev, -EACCES);
    ManualClock clock;
    V4l2Camera cam = rig.camera();
    drivers::CameraWatchdog wd(cam, clock);
    assert_int_equal(wd.start(), -EACCES);
    assert_non_null(std::strstr(wd.last_error(), "Permission denied"));
    rig.sys.fail_open(kDev, 0);
    Frame f;
    assert_int_equal(wd.dequeue(f, 50 * kNsPerMs), -EAGAIN);  // before the back-off
    assert_false(rig.dev->streaming());
    assert_int_equal(wd.dequeue(f, 50 * kNsPerMs), -EAGAIN);
    assert_int_equal(wd.dequeue(f, 50 * kNsPerMs), -EAGAIN);
    assert_true(rig.dev->streaming());
    assert_int_equal(wd.health().open_failures, 1);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_negotiates_mjpeg_90fps_manual_exposure),
        cmocka_unit_test(test_frames_carry_data_timestamp_sequence),
        cmocka_unit_test(test_a_non_monotonic_timestamp_is_replaced_at_dequeue),
        cmocka_unit_test(test_sequence_gaps_count_as_drops),
        cmocka_unit_test(test_a_repeated_sequence_number_is_no_drop),
        cmocka_unit_test(test_error_buffers_are_requeued_and_counted),
        cmocka_unit_test(test_io_errors_are_reported),
        cmocka_unit_test(test_format_fallbacks),
        cmocka_unit_test(test_start_failures_release_everything),
        cmocka_unit_test(test_watchdog_reopens_after_unplug_with_backoff),
        cmocka_unit_test(test_watchdog_closes_a_silent_camera),
        cmocka_unit_test(test_watchdog_start_failure_keeps_retrying),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
