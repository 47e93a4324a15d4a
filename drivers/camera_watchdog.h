// Keeps a camera streaming: a Camera decorator that notices when no frame
// has come for `timeout` (500 ms: ~45 frames at 90 fps) or when the device
// reports an error such as -ENODEV (USB unplug), marks the camera unhealthy,
// closes it, and reopens it with exponential back-off. Meanwhile dequeue()
// waits out its timeout and returns -EAGAIN, so the frame loop keeps its
// rhythm and the rest of the firmware (IMU, telemetry) keeps running.
#pragma once

#include <atomic>
#include <cstdint>

#include "hal/camera.h"
#include "hal/clock.h"

namespace suelo::drivers {

struct WatchdogParams {
    hal::TimeNs timeout = 500 * hal::kNsPerMs;
    hal::TimeNs first_backoff = 100 * hal::kNsPerMs;
    hal::TimeNs max_backoff = 2 * hal::kNsPerSec;
};

struct CameraHealth {
    bool healthy = false;        // streaming and frames arriving
    uint64_t timeouts = 0;       // no frame within the timeout
    uint64_t device_errors = 0;  // dequeue errors that closed the device
    uint64_t reopens = 0;        // successful reopen after a failure
    uint64_t open_failures = 0;
};

class CameraWatchdog final : public hal::Camera {
  public:
    CameraWatchdog(hal::Camera& inner, hal::Clock& clock, WatchdogParams params = {});

    // Opens the camera: its result (the caller decides whether a camera
    // missing at start-up is fatal). On failure dequeue() keeps retrying.
    int start() override;
    int stop() override;
    int dequeue(hal::Frame& out, hal::TimeNs timeout) override;
    int requeue(const hal::Frame& frame) override;
    const char* last_error() const override { return inner_.last_error(); }
    // Safe to call from another thread.
    CameraHealth health() const;

  private:
    void close_after_failure(hal::TimeNs now);
    int try_reopen(hal::TimeNs now);

    hal::Camera& inner_;
    hal::Clock& clock_;
    WatchdogParams params_;
    bool wanted_ = false;  // start() called and no stop()
    bool open_ = false;
    hal::TimeNs last_frame_ = 0;
    hal::TimeNs next_try_ = 0;
    hal::TimeNs backoff_ = 0;
    std::atomic<bool> healthy_{false};
    std::atomic<uint64_t> timeouts_{0}, device_errors_{0}, reopens_{0}, open_failures_{0};
};

}  // namespace suelo::drivers
