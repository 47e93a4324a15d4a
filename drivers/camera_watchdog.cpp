#include "drivers/camera_watchdog.h"

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "base/log.h"

namespace suelo::drivers {

CameraWatchdog::CameraWatchdog(hal::Camera& inner, hal::Clock& clock, WatchdogParams params)
    : inner_(inner), clock_(clock), params_(params), backoff_(params.first_backoff) {}

int CameraWatchdog::start() {
    wanted_ = true;
    const hal::TimeNs now = clock_.now();
    const int r = inner_.start();
    if (r < 0) {
        open_failures_.fetch_add(1, std::memory_order_relaxed);
        next_try_ = now + backoff_;
        return r;
    }
    open_ = true;
    last_frame_ = now;
    return 0;
}

int CameraWatchdog::stop() {
    wanted_ = false;
    healthy_.store(false);
    if (!open_) return 0;
    open_ = false;
    return inner_.stop();
}

void CameraWatchdog::close_after_failure(hal::TimeNs now) {
    healthy_.store(false);
    inner_.stop();
    open_ = false;
    next_try_ = now + backoff_;
    backoff_ = std::min(2 * backoff_, params_.max_backoff);
}

int CameraWatchdog::try_reopen(hal::TimeNs now) {
    const int r = inner_.start();
    if (r < 0) {
        open_failures_.fetch_add(1, std::memory_order_relaxed);
        LOG_WARN_RL("camera", "reopen failed (%s), next try in %lld ms", inner_.last_error(),
                    static_cast<long long>(backoff_ / hal::kNsPerMs));
        next_try_ = now + backoff_;
        backoff_ = std::min(2 * backoff_, params_.max_backoff);
        return r;
    }
    reopens_.fetch_add(1, std::memory_order_relaxed);
    LOG_INFO("camera", "camera reopened");
    open_ = true;
    last_frame_ = now;
    return 0;
}

int CameraWatchdog::dequeue(hal::Frame& out, hal::TimeNs timeout) {
    if (!wanted_) return -ENODEV;
    hal::TimeNs now = clock_.now();
    if (!open_) {
        if (now < next_try_ || try_reopen(now) < 0) {
            // Wait as the camera would have, then report "no frame yet".
            if (timeout > 0) clock_.sleep_until(std::min(now + timeout, next_try_));
            return -EAGAIN;
        }
    }
    const int r = inner_.dequeue(out, timeout);
    now = clock_.now();
    if (r == 0) {
        last_frame_ = now;
        backoff_ = params_.first_backoff;
        healthy_.store(true, std::memory_order_relaxed);
        return 0;
    }
    if (r == -ENODATA) return r;  // end of a recording
    if (r == -EAGAIN) {
        if (now - last_frame_ >= params_.timeout) {
            timeouts_.fetch_add(1, std::memory_order_relaxed);
            LOG_WARN("camera", "no frame for %lld ms: closing the camera, reopening in %lld ms",
                     static_cast<long long>((now - last_frame_) / hal::kNsPerMs),
                     static_cast<long long>(backoff_ / hal::kNsPerMs));
            close_after_failure(now);
        }
        return -EAGAIN;
    }
    if (r == -ENODEV || r == -EBADF || r == -ENXIO) {
        device_errors_.fetch_add(1, std::memory_order_relaxed);
        LOG_WARN("camera", "camera lost (%s): closing it, reopening in %lld ms",
                 inner_.last_error(), static_cast<long long>(backoff_ / hal::kNsPerMs));
        close_after_failure(now);
        return -EAGAIN;
    }
    return r;  // one bad frame (-EIO...): the caller counts it; the timeout covers the rest
}

int CameraWatchdog::requeue(const hal::Frame& frame) {
    if (!open_) return 0;  // the buffer went with the closed device
    return inner_.requeue(frame);
}

CameraHealth CameraWatchdog::health() const {
    CameraHealth h;
    h.healthy = healthy_.load(std::memory_order_relaxed);
    h.timeouts = timeouts_.load(std::memory_order_relaxed);
    h.device_errors = device_errors_.load(std::memory_order_relaxed);
    h.reopens = reopens_.load(std::memory_order_relaxed);
    h.open_failures = open_failures_.load(std::memory_order_relaxed);
    return h;
}

}  // namespace suelo::drivers
