#include "dataset/replay_devices.h"

#include "base/input_file.h"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace suelo::hal {

ReplayCamera::ReplayCamera(const EurocDataset& ds, Clock& clock)
    : ds_(ds), clock_(clock), buffer_(kMaxFrameBytes), faults_(ds.frames.size(), 0) {}

int ReplayCamera::start() {
    started_ = true;
    return 0;
}

int ReplayCamera::stop() {
    started_ = false;
    return 0;
}

// Reads one frame file whole into the buffer. 0, or a negative errno /
// kNotRegular / kTooBig.
int ReplayCamera::read_frame(const std::string& path, size_t& len) {
    // Through the checks of every outside file (base/input_file.h), without
    // allocating: a FIFO (or a device) in place of a frame never blocks the
    // replay; only regular files within the frame bound are read.
    len = 0;
    const InputOpen in = open_input(path.c_str(), InputKind::kFrame);
    if (in.refusal == InputRefusal::kNotRegular) return kNotRegular;
    if (in.refusal == InputRefusal::kTooLarge) return kTooBig;
    if (in.fd < 0) return -in.sys_errno;
    int r = 0;
    while (r == 0 && len < buffer_.size()) {
        const ssize_t n = ::read(in.fd, buffer_.data() + len, buffer_.size() - len);
        if (n == 0) break;
        if (n < 0 && errno != EINTR) r = -errno;
        if (n > 0) len += static_cast<size_t>(n);
    }
    if (r == 0 && len == buffer_.size()) r = kTooBig;  // grew while read
    ::close(in.fd);
    return r;
}

const char* ReplayCamera::fault_name(int fault) {
    if (fault == kNotRegular) return "not a regular file";
    if (fault == kTooBig) return "larger than 4 MiB";
    return std::strerror(-fault);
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
    size_t len = 0;
    if (const int r = read_frame(f.path, len); r < 0) {
        faults_[next_ - 1] = r;
        ++faulty_;
        std::snprintf(error_, sizeof error_, "%s: %s", f.path.c_str(), fault_name(r));
        return -EIO;
    }
    out.data = buffer_.data();
    out.bytes = len;
    out.width = static_cast<uint16_t>(ds_.width);
    out.height = static_cast<uint16_t>(ds_.height);
    out.stride = 0;
    // Recorded frames are files, JPEG (MJPEG as the camera sent it) or PNG:
    // their consumers tell which from the bytes (drivers/image_file.h).
    out.format = PixelFormat::kImageFile;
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
