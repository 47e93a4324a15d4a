// V4L2 capture (UVC cameras such as the OV7251 module), written against the
// kernel API through hal::Sys: VIDIOC_QUERYCAP, format negotiation (MJPEG
// preferred, then GREY, then YUYV, at the configured size), the frame rate
// through VIDIOC_S_PARM, manual exposure and gain through VIDIOC_S_CTRL, and
// mmap streaming: REQBUFS (at least 4 buffers), QUERYBUF + mmap, QBUF all,
// STREAMON; then poll + DQBUF / QBUF per frame.
//
// Frames carry the kernel's timestamp (CLOCK_MONOTONIC, the same clock as
// hal/linux/clock_linux.h) and sequence number; a gap in the sequence counts
// as dropped frames. A buffer whose timestamp is not flagged MONOTONIC
// (UNKNOWN: old drivers stamp CLOCK_REALTIME; COPY: a value from elsewhere)
// is stamped with the given monotonic clock at dequeue instead, warned about
// once and counted: a time on another clock would put the frame hours away
// from the IMU samples. Buffers the driver flags V4L2_BUF_FLAG_ERROR (UVC
// payload errors) are requeued and counted, never handed out.
//
// start() opens and negotiates; stop() closes everything, so start() again
// after an unplug (-ENODEV) reopens the device (drivers/camera_watchdog.h
// does that with back-off).
#pragma once

#include <linux/videodev2.h>
#include <sys/time.h>

#include <atomic>
#include <cstdint>
#include <string>

#include "hal/camera.h"
#include "hal/linux/sys.h"

namespace suelo::hal {

struct V4l2Settings {
    std::string device = "/dev/video0";
    int width = 640;
    int height = 480;
    int fps = 90;
    bool auto_exposure = false;  // the robot's LED lights the floor
    int exposure_us = 2000;      // manual exposure (V4L2 unit: 100 us)
    int gain = -1;               // -1: leave the device's gain alone
    int buffers = 6;             // requested; fewer than 4 granted is an error
};

// error_buffers: V4L2_BUF_FLAG_ERROR or empty payloads; io_errors: failed
// DQBUF/QBUF/poll.
using V4l2Stats = CaptureStats;

class V4l2Camera final : public Camera, public CaptureCounters {
  public:
    // clock: the monotonic clock the firmware runs on (for frames whose
    // kernel timestamp is not monotonic).
    V4l2Camera(Sys& sys, V4l2Settings settings, const Clock& clock);
    ~V4l2Camera() override;
    V4l2Camera(const V4l2Camera&) = delete;
    V4l2Camera& operator=(const V4l2Camera&) = delete;

    int start() override;
    int stop() override;
    int dequeue(Frame& out, TimeNs timeout) override;
    int requeue(const Frame& frame) override;
    const char* last_error() const override { return error_; }

    // What was negotiated (valid after start()).
    PixelFormat format() const { return format_; }
    int frame_rate() const { return fps_; }  // as granted by the driver, 0 if unknown
    int buffer_count() const { return nbuf_; }
    // Safe to call from another thread (the status message).
    V4l2Stats stats() const override;

  private:
    static constexpr int kMaxBuffers = 16;
    int fail(int err, const char* what);  // records the message, returns err
    int negotiate_format();
    int set_frame_rate();
    void set_controls();
    int map_buffers();
    void release();
    TimeNs frame_time(uint32_t flags, const timeval& stamp);  // see the top
    int wait_readable(TimeNs timeout);
    void account_sequence(uint32_t sequence);
    void fill_frame(const v4l2_buffer& b, Frame& out);

    Sys& sys_;
    V4l2Settings settings_;
    const Clock& clock_;
    bool warned_clock_ = false;
    int fd_ = -1;
    bool streaming_ = false;
    PixelFormat format_ = PixelFormat::kMjpeg;
    const char* format_name_ = "MJPG";
    uint32_t stride_ = 0;
    int fps_ = 0;
    int nbuf_ = 0;
    struct Mapping {
        void* addr = nullptr;
        size_t length = 0;
        bool queued = false;
    } maps_[kMaxBuffers];
    bool have_sequence_ = false;
    uint32_t last_sequence_ = 0;
    struct Counters {
        std::atomic<uint64_t> frames{0}, dropped{0}, error_buffers{0}, io_errors{0}, opens{0},
            restamped{0}, repeated{0};
    } stats_;
    char error_[200] = "";
};

}  // namespace suelo::hal
