#include "hal/replay/replay_devices.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace suelo::hal {

ReplayCamera::ReplayCamera(const EurocDataset& ds, Clock& clock)
    : ds_(ds), clock_(clock), buffer_(kMaxFrameBytes) {}

int ReplayCamera::start() {
    started_ = true;
    return 0;
}

int ReplayCamera::stop() {
    started_ = false;
    return 0;
}

int ReplayCamera::dequeue(Frame& out, TimeNs timeout) {
    if (!started_) return -EBADF;
    if (lent_) return -EBUSY;  // one buffer: give it back first
    if (next_ >= ds_.frames.size()) return -ENODATA;
    const DatasetFrame& f = ds_.frames[next_];
    if (f.t > clock_.now()) {
        if (timeout <= 0) return -EAGAIN;
        const TimeNs until = clock_.now() + timeout;
        clock_.sleep_until(f.t < until ? f.t : until);
        if (f.t > clock_.now()) return -EAGAIN;
    }
    ++next_;
    const int fd = ::open(f.path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) {
        std::snprintf(error_, sizeof error_, "%s: %s", f.path.c_str(), std::strerror(errno));
        return -EIO;
    }
    size_t len = 0;
    ssize_t n;
    while (len < buffer_.size() && (n = ::read(fd, buffer_.data() + len, buffer_.size() - len)) > 0)
        len += static_cast<size_t>(n);
    const bool too_big = len == buffer_.size();
    ::close(fd);
    if (too_big) {
        std::snprintf(error_, sizeof error_, "%s: larger than %zu bytes", f.path.c_str(),
                      buffer_.size());
        return -EIO;
    }
    out.data = buffer_.data();
    out.bytes = len;
    out.width = static_cast<uint16_t>(ds_.width);
    out.height = static_cast<uint16_t>(ds_.height);
    out.stride = 0;
    // Recorded frames are JPEG (MJPEG as the camera sent it) or PNG.
    static const uint8_t kPngSignature[4] = {0x89, 'P', 'N', 'G'};
    out.format = len >= 4 && std::memcmp(buffer_.data(), kPngSignature, 4) == 0
                     ? PixelFormat::kPng
                     : PixelFormat::kMjpeg;
    out.timestamp = f.t;
    out.sequence = static_cast<uint32_t>(next_ - 1);
    out.buffer_index = 0;
    lent_ = true;
    return 0;
}

int ReplayCamera::requeue(const Frame& frame) {
    if (!lent_ || frame.buffer_index != 0) return -EINVAL;
    lent_ = false;
    return 0;
}

int ReplayImu::poll_mag(MagSample& out) {
    if (next_mag_ >= ds_.mag.size() || ds_.mag[next_mag_].t > clock_.now()) return 0;
    out = ds_.mag[next_mag_++];
    return 1;
}

int ReplayImu::poll(ImuSample& out) {
    if (next_ >= ds_.imu.size() || ds_.imu[next_].t > clock_.now()) return 0;
    out = ds_.imu[next_++];
    return 1;
}

}  // namespace suelo::hal
