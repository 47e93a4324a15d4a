// Camera: a queue of driver-owned buffers. dequeue() lends the next filled
// buffer to the caller, who gives it back with requeue() once done with it.
#pragma once

#include <cstddef>
#include <cstdint>

#include "hal/clock.h"

namespace suelo::hal {

// What a buffer holds: a camera's raw or MJPEG frames, or a whole image
// file (a recorded frame; drivers/image_file.h says which encoding).
enum class PixelFormat : uint8_t { kGrey8, kMjpeg, kYuyv, kImageFile };

struct Frame {
    const uint8_t* data = nullptr;
    size_t bytes = 0;  // payload size (compressed size for MJPEG and image files)
    uint16_t width = 0;
    uint16_t height = 0;
    uint32_t stride = 0;  // bytes per row for raw formats
    PixelFormat format = PixelFormat::kGrey8;
    TimeNs timestamp = 0;   // exposure time on the HAL clock
    uint32_t sequence = 0;  // driver frame counter; gaps are drops
    int buffer_index = -1;  // the driver's buffer, for requeue()
};

// The capture counters a camera backend keeps (V4L2 on the robot), for the
// status line; the robot sees them through this, not through the backend.
struct CaptureStats {
    uint64_t frames = 0;         // frames handed out
    uint64_t dropped = 0;        // sequence gaps
    uint64_t error_buffers = 0;  // buffers flagged as errors or empty payloads
    uint64_t io_errors = 0;      // failed dequeue/requeue/poll
    uint64_t opens = 0;          // successful start()s
    uint64_t restamped = 0;      // frames stamped at dequeue (kernel stamp not monotonic)
    uint64_t repeated = 0;       // frames whose sequence number did not advance
};

class CaptureCounters {
  public:
    virtual ~CaptureCounters() = default;
    virtual CaptureStats stats() const = 0;
};

class Camera {
  public:
    virtual ~Camera() = default;
    virtual int start() = 0;
    virtual int stop() = 0;
    // Waits up to timeout for a frame. Returns 0 with out filled, -EAGAIN on
    // timeout, -ENODATA at the end of a recorded stream, or a negative errno.
    virtual int dequeue(Frame& out, TimeNs timeout) = 0;
    // Returns a buffer obtained from dequeue(). 0 or a negative errno.
    virtual int requeue(const Frame& frame) = 0;
    // What went wrong in the last failed call, for messages ("" if unknown).
    virtual const char* last_error() const { return ""; }
};

}  // namespace suelo::hal
