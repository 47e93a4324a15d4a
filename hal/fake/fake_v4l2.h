// An emulated V4L2 capture device (a UVC camera as uvcvideo presents it) for
// FakeSys: QUERYCAP, ENUM_FMT / S_FMT with the driver adjusting what it
// cannot do, S_PARM, S_CTRL, and the mmap buffer queue state machine
// (REQBUFS, QUERYBUF, QBUF, DQBUF, STREAMON/OFF) with the kernel's error
// codes. The test delivers frames; a frame that finds no queued buffer is
// dropped and its sequence number skipped, as in the kernel. Faults: the
// next N calls of one ioctl fail with an errno, buffers flagged
// V4L2_BUF_FLAG_ERROR, unplug (ENODEV everywhere, POLLERR), and a sequence
// number handed out twice (vivid does it, seen by the kernel test: its
// capture thread fills two buffers with one number when it catches up).
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <vector>

#include "hal/clock.h"
#include "hal/fake/fake_sys.h"

namespace suelo::hal {

class FakeV4l2Device final : public FakeNode {
  public:
    struct Options {
        std::vector<uint32_t> formats;  // fourccs offered (default MJPG, YUYV)
        uint32_t max_width = 640, max_height = 480;
        bool can_set_fps = true;
        uint32_t max_fps = 90;
        uint32_t max_buffers = 8;  // REQBUFS grants at most this many
        bool streaming_cap = true;
        std::vector<uint32_t> controls;  // control ids S_CTRL accepts (default exposure, gain)
        // The clock bits of v4l2_buffer.flags (uvcvideo: monotonic, start of exposure).
        uint32_t timestamp_flags = 0x2000 | 0x10000;  // TIMESTAMP_MONOTONIC | TSTAMP_SRC_SOE
    };
    FakeV4l2Device();
    explicit FakeV4l2Device(Options options);

    int ioctl(unsigned long request, void* arg) override;
    void* mmap(size_t len, off_t offset) override;
    short poll_events(short events) override;
    void closed() override;

    // A frame from the sensor at time t. Returns the buffer index it went
    // into, or -1 when it was dropped (no buffer queued, or not streaming).
    int deliver(const uint8_t* data, size_t len, TimeNs t, bool error_flag = false);
    // The next `count` calls of ioctl `request` fail with err (negative errno).
    void fail_next(unsigned long request, int count, int err);
    void unplug() { unplugged_ = true; }
    // The next frame delivered carries the previous frame's sequence number.
    void repeat_sequence() { repeat_sequence_ = true; }

    bool streaming() const { return streaming_; }
    size_t buffer_count() const { return buffers_.size(); }
    size_t queued() const;
    uint32_t pixelformat() const { return pixelformat_; }
    uint32_t fps() const { return fps_; }
    // Last value set per control id.
    const std::map<uint32_t, int>& controls() const { return control_values_; }
    uint64_t dropped() const { return dropped_; }

  private:
    enum class State { kUser, kQueued, kDone };
    struct Buffer {
        std::vector<uint8_t> memory;
        State state = State::kUser;
        uint32_t bytesused = 0;
        uint32_t sequence = 0;
        uint32_t flags = 0;
        TimeNs timestamp = 0;
    };
    int handle(unsigned long request, void* arg);
    // One ioctl each (handle() dispatches).
    int query_cap(void* arg);
    int enum_format(void* arg);
    int format(unsigned long request, void* arg);
    int set_param(void* arg);
    int set_control(void* arg);
    int request_buffers(void* arg);
    int query_buffer(void* arg);
    int queue_buffer(void* arg);
    int dequeue_buffer(void* arg);
    int stream_on(void* arg);
    int stream_off(void* arg);
    void free_buffers();

    Options opt_;
    uint32_t pixelformat_ = 0;
    uint32_t width_ = 0, height_ = 0;
    uint32_t fps_ = 30;
    std::vector<Buffer> buffers_;
    std::deque<uint32_t> queue_;  // queued, in QBUF order
    std::deque<uint32_t> done_;   // filled, in capture order
    bool streaming_ = false;
    bool unplugged_ = false;
    bool repeat_sequence_ = false;
    uint32_t sequence_ = 0;
    uint64_t dropped_ = 0;
    std::map<uint32_t, int> control_values_;
    std::map<unsigned long, std::pair<int, int>> failures_;  // request -> (count, err)
};

}  // namespace suelo::hal
