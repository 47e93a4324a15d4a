#include "hal/linux/v4l2_camera.h"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstdarg>
#include <cstdio>
#include <cstring>

#include "base/log.h"

namespace suelo::hal {
namespace {

// ioctl, retried on EINTR as every V4L2 program must.
int xioctl(Sys& sys, int fd, unsigned long request, void* arg) {
    int r;
    do {
        r = sys.ioctl(fd, request, arg);
    } while (r == -EINTR);
    return r;
}

struct FormatChoice {
    uint32_t fourcc;
    PixelFormat format;
    const char* name;
};

// In order of preference: MJPEG is what the OV7251 UVC module streams at
// 90 fps; GREY and YUYV need no decoding but are often limited to 30 fps.
constexpr FormatChoice kFormats[] = {
    {V4L2_PIX_FMT_MJPEG, PixelFormat::kMjpeg, "MJPG"},
    {V4L2_PIX_FMT_GREY, PixelFormat::kGrey8, "GREY"},
    {V4L2_PIX_FMT_YUYV, PixelFormat::kYuyv, "YUYV"},
};

}  // namespace

V4l2Camera::V4l2Camera(Sys& sys, V4l2Settings settings, const Clock& clock)
    : sys_(sys), settings_(std::move(settings)), clock_(clock) {}

V4l2Camera::~V4l2Camera() {
    release();
}

int V4l2Camera::fail(int err, const char* what) {
    std::snprintf(error_, sizeof error_, "%s: %s: %s", settings_.device.c_str(), what,
                  std::strerror(-err));
    return err;
}

int V4l2Camera::start() {
    if (fd_ >= 0) return 0;
    const int fd = sys_.open(settings_.device.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) return fail(fd, "open");
    fd_ = fd;

    v4l2_capability cap{};
    int r = xioctl(sys_, fd_, VIDIOC_QUERYCAP, &cap);
    if (r < 0) {
        release();
        return fail(r, "VIDIOC_QUERYCAP (not a V4L2 device?)");
    }
    const uint32_t caps =
        (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
    if (!(caps & V4L2_CAP_VIDEO_CAPTURE) || !(caps & V4L2_CAP_STREAMING)) {
        release();
        std::snprintf(error_, sizeof error_,
                      "%s: '%s' (%s) is not a streaming capture device (caps 0x%08x)",
                      settings_.device.c_str(), reinterpret_cast<const char*>(cap.card),
                      reinterpret_cast<const char*>(cap.driver), caps);
        return -ENODEV;
    }
    if ((r = negotiate_format()) < 0 || (r = set_frame_rate()) < 0) {
        release();
        return r;
    }
    set_controls();
    if ((r = map_buffers()) < 0) {
        release();
        return r;
    }
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    r = xioctl(sys_, fd_, VIDIOC_STREAMON, &type);
    if (r < 0) {
        release();
        return fail(r, "VIDIOC_STREAMON");
    }
    streaming_ = true;
    have_sequence_ = false;
    ++stats_.opens;
    LOG_INFO("camera", "%s: '%s' %dx%d %s at %d fps, %d buffers", settings_.device.c_str(),
             reinterpret_cast<const char*>(cap.card), settings_.width, settings_.height,
             format_name_, fps_, nbuf_);
    return 0;
}

int V4l2Camera::negotiate_format() {
    // What the device offers.
    bool offered[3] = {false, false, false};
    for (uint32_t i = 0; i < 64; ++i) {
        v4l2_fmtdesc d{};
        d.index = i;
        d.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        const int r = xioctl(sys_, fd_, VIDIOC_ENUM_FMT, &d);
        if (r == -EINVAL) break;  // end of the list
        if (r < 0) return fail(r, "VIDIOC_ENUM_FMT");
        for (int k = 0; k < 3; ++k)
            offered[k] |= d.pixelformat == kFormats[k].fourcc;
    }
    char tried[64] = "";
    for (int k = 0; k < 3; ++k) {
        if (!offered[k]) continue;
        v4l2_format f{};
        f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        f.fmt.pix.width = static_cast<uint32_t>(settings_.width);
        f.fmt.pix.height = static_cast<uint32_t>(settings_.height);
        f.fmt.pix.pixelformat = kFormats[k].fourcc;
        f.fmt.pix.field = V4L2_FIELD_NONE;
        const int r = xioctl(sys_, fd_, VIDIOC_S_FMT, &f);
        if (r < 0) return fail(r, "VIDIOC_S_FMT");
        // The driver adjusts what it cannot do; only an exact match will do,
        // the camera model (intrinsics) is for this size.
        if (f.fmt.pix.pixelformat == kFormats[k].fourcc &&
            f.fmt.pix.width == static_cast<uint32_t>(settings_.width) &&
            f.fmt.pix.height == static_cast<uint32_t>(settings_.height)) {
            format_ = kFormats[k].format;
            format_name_ = kFormats[k].name;
            stride_ = f.fmt.pix.bytesperline;
            if (stride_ == 0)
                stride_ = static_cast<uint32_t>(settings_.width) *
                          (format_ == PixelFormat::kYuyv ? 2u : 1u);
            return 0;
        }
        std::snprintf(tried + std::strlen(tried), sizeof tried - std::strlen(tried), " %s->%ux%u",
                      kFormats[k].name, f.fmt.pix.width, f.fmt.pix.height);
    }
    std::snprintf(error_, sizeof error_, "%s: no MJPG, GREY or YUYV format at %dx%d (offered:%s)",
                  settings_.device.c_str(), settings_.width, settings_.height,
                  tried[0] ? tried : " none of them");
    return -EINVAL;
}

int V4l2Camera::set_frame_rate() {
    v4l2_streamparm p{};
    p.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    p.parm.capture.timeperframe.numerator = 1;
    p.parm.capture.timeperframe.denominator = static_cast<uint32_t>(settings_.fps);
    const int r = xioctl(sys_, fd_, VIDIOC_S_PARM, &p);
    if (r < 0) return fail(r, "VIDIOC_S_PARM");
    const v4l2_fract tpf = p.parm.capture.timeperframe;
    fps_ = tpf.numerator ? static_cast<int>(tpf.denominator / tpf.numerator) : 0;
    if (!(p.parm.capture.capability & V4L2_CAP_TIMEPERFRAME)) {
        LOG_WARN("camera", "%s: the driver cannot set the frame rate; it runs at its own",
                 settings_.device.c_str());
    } else if (fps_ != settings_.fps) {
        LOG_WARN("camera", "%s: asked for %d fps, the driver granted %d", settings_.device.c_str(),
                 settings_.fps, fps_);
    }
    return 0;
}

void V4l2Camera::set_controls() {
    struct Ctrl {
        uint32_t id;
        int value;
        const char* name;
    };
    Ctrl ctrls[3];
    int n = 0;
    if (settings_.auto_exposure) {
        ctrls[n++] = {V4L2_CID_EXPOSURE_AUTO, V4L2_EXPOSURE_APERTURE_PRIORITY, "auto exposure"};
    } else {
        ctrls[n++] = {V4L2_CID_EXPOSURE_AUTO, V4L2_EXPOSURE_MANUAL, "manual exposure"};
        ctrls[n++] = {V4L2_CID_EXPOSURE_ABSOLUTE, (settings_.exposure_us + 50) / 100,
                      "exposure_absolute"};
    }
    if (settings_.gain >= 0) ctrls[n++] = {V4L2_CID_GAIN, settings_.gain, "gain"};
    for (int i = 0; i < n; ++i) {
        v4l2_control c{};
        c.id = ctrls[i].id;
        c.value = ctrls[i].value;
        const int r = xioctl(sys_, fd_, VIDIOC_S_CTRL, &c);
        // Not fatal (the frames still come), but never silent.
        if (r < 0)
            LOG_WARN("camera", "%s: setting %s to %d failed: %s", settings_.device.c_str(),
                     ctrls[i].name, ctrls[i].value, std::strerror(-r));
    }
}

int V4l2Camera::map_buffers() {
    v4l2_requestbuffers req{};
    req.count = static_cast<uint32_t>(settings_.buffers);
    req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    req.memory = V4L2_MEMORY_MMAP;
    int r = xioctl(sys_, fd_, VIDIOC_REQBUFS, &req);
    if (r < 0) return fail(r, "VIDIOC_REQBUFS");
    if (req.count < 4 || req.count > kMaxBuffers) {
        std::snprintf(error_, sizeof error_, "%s: the driver granted %u buffers (need 4 to %d)",
                      settings_.device.c_str(), req.count, kMaxBuffers);
        nbuf_ = static_cast<int>(req.count > kMaxBuffers ? 0 : req.count);
        return -ENOMEM;
    }
    nbuf_ = static_cast<int>(req.count);
    for (int i = 0; i < nbuf_; ++i) {
        v4l2_buffer b{};
        b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        b.memory = V4L2_MEMORY_MMAP;
        b.index = static_cast<uint32_t>(i);
        if ((r = xioctl(sys_, fd_, VIDIOC_QUERYBUF, &b)) < 0) return fail(r, "VIDIOC_QUERYBUF");
        void* p = sys_.mmap(b.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_,
                            static_cast<off_t>(b.m.offset));
        if (p == MAP_FAILED) return fail(-ENOMEM, "mmap of a capture buffer");
        maps_[i].addr = p;
        maps_[i].length = b.length;
    }
    for (int i = 0; i < nbuf_; ++i) {
        v4l2_buffer b{};
        b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        b.memory = V4L2_MEMORY_MMAP;
        b.index = static_cast<uint32_t>(i);
        if ((r = xioctl(sys_, fd_, VIDIOC_QBUF, &b)) < 0) return fail(r, "VIDIOC_QBUF");
        maps_[i].queued = true;
    }
    return 0;
}

void V4l2Camera::release() {
    if (fd_ < 0) return;
    if (streaming_) {
        int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        xioctl(sys_, fd_, VIDIOC_STREAMOFF, &type);  // fails after an unplug; nothing to do
        streaming_ = false;
    }
    for (int i = 0; i < kMaxBuffers; ++i) {
        if (maps_[i].addr) sys_.munmap(maps_[i].addr, maps_[i].length);
        maps_[i] = Mapping{};
    }
    if (nbuf_ > 0) {
        // Frees the driver's buffers so the next start() can ask again.
        v4l2_requestbuffers req{};
        req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        req.memory = V4L2_MEMORY_MMAP;
        xioctl(sys_, fd_, VIDIOC_REQBUFS, &req);
    }
    nbuf_ = 0;
    sys_.close(fd_);
    fd_ = -1;
}

V4l2Stats V4l2Camera::stats() const {
    V4l2Stats s;
    s.frames = stats_.frames.load(std::memory_order_relaxed);
    s.dropped = stats_.dropped.load(std::memory_order_relaxed);
    s.error_buffers = stats_.error_buffers.load(std::memory_order_relaxed);
    s.io_errors = stats_.io_errors.load(std::memory_order_relaxed);
    s.opens = stats_.opens.load(std::memory_order_relaxed);
    s.restamped = stats_.restamped.load(std::memory_order_relaxed);
    s.repeated = stats_.repeated.load(std::memory_order_relaxed);
    return s;
}

TimeNs V4l2Camera::frame_time(uint32_t flags, const timeval& stamp) {
    const uint32_t clock = flags & V4L2_BUF_FLAG_TIMESTAMP_MASK;
    if (clock == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC)
        return static_cast<TimeNs>(stamp.tv_sec) * kNsPerSec +
               static_cast<TimeNs>(stamp.tv_usec) * kNsPerUs;
    if (!warned_clock_) {
        warned_clock_ = true;
        LOG_WARN("camera",
                 "%s: buffer timestamps are %s, not monotonic: stamping frames at dequeue",
                 settings_.device.c_str(),
                 clock == V4L2_BUF_FLAG_TIMESTAMP_COPY ? "copied (COPY)" : "of unknown clock");
    }
    ++stats_.restamped;
    return clock_.now();
}

int V4l2Camera::stop() {
    release();
    return 0;
}

// 1: readable, -EAGAIN: nothing within the timeout, else a negative errno.
int V4l2Camera::wait_readable(TimeNs timeout) {
    pollfd p{fd_, POLLIN, 0};
    const int timeout_ms = static_cast<int>((timeout + kNsPerMs - 1) / kNsPerMs);
    const int r = sys_.poll(&p, 1, timeout_ms);
    if (r == -EINTR || r == 0) return -EAGAIN;
    if (r < 0) {
        ++stats_.io_errors;
        return fail(r, "poll");
    }
    // An unplugged UVC device reports POLLERR; DQBUF then says ENODEV.
    if ((p.revents & (POLLERR | POLLHUP | POLLNVAL)) && !(p.revents & POLLIN)) {
        ++stats_.io_errors;
        std::snprintf(error_, sizeof error_, "%s: device error (poll revents 0x%x)",
                      settings_.device.c_str(), p.revents);
        return -ENODEV;
    }
    return 1;
}

// A gap in the driver's sequence numbers is frames it dropped. The step is
// taken modulo 2^32 as a signed number: the counter wraps, and a driver may
// hand out two buffers with one number (vivid does when its capture thread
// catches up), which is no drop and must not count as 2^32 - 1 of them.
void V4l2Camera::account_sequence(uint32_t sequence) {
    const int32_t step = static_cast<int32_t>(sequence - last_sequence_);
    if (have_sequence_ && step > 1)
        stats_.dropped.fetch_add(static_cast<uint64_t>(step - 1), std::memory_order_relaxed);
    else if (have_sequence_ && step <= 0)
        stats_.repeated.fetch_add(1, std::memory_order_relaxed);
    have_sequence_ = true;
    last_sequence_ = sequence;
}

void V4l2Camera::fill_frame(const v4l2_buffer& b, Frame& out) {
    out.data = static_cast<const uint8_t*>(maps_[b.index].addr);
    out.bytes = b.bytesused;
    out.width = static_cast<uint16_t>(settings_.width);
    out.height = static_cast<uint16_t>(settings_.height);
    out.stride = stride_;
    out.format = format_;
    out.timestamp = frame_time(b.flags, b.timestamp);
    out.sequence = b.sequence;
    out.buffer_index = static_cast<int>(b.index);
    ++stats_.frames;
}

int V4l2Camera::dequeue(Frame& out, TimeNs timeout) {
    if (fd_ < 0 || !streaming_) return -ENODEV;
    for (;;) {
        int r = wait_readable(timeout);
        if (r < 0) return r;
        v4l2_buffer b{};
        b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        b.memory = V4L2_MEMORY_MMAP;
        r = xioctl(sys_, fd_, VIDIOC_DQBUF, &b);
        if (r == -EAGAIN) {
            if (timeout <= 0) return -EAGAIN;
            timeout = 0;  // spurious wake-up: one more look without waiting
            continue;
        }
        if (r < 0) {
            ++stats_.io_errors;
            return fail(r, "VIDIOC_DQBUF");
        }
        if (b.index >= static_cast<uint32_t>(nbuf_)) {
            ++stats_.io_errors;
            std::snprintf(error_, sizeof error_, "%s: DQBUF returned buffer %u of %d",
                          settings_.device.c_str(), b.index, nbuf_);
            return -EIO;
        }
        Mapping& m = maps_[b.index];
        m.queued = false;
        account_sequence(b.sequence);
        if ((b.flags & V4L2_BUF_FLAG_ERROR) || b.bytesused == 0 || b.bytesused > m.length) {
            ++stats_.error_buffers;
            Frame bad;
            bad.buffer_index = static_cast<int>(b.index);
            r = requeue(bad);
            if (r < 0) return r;
            timeout = 0;  // look for a good one already waiting, else return
            continue;
        }
        fill_frame(b, out);
        return 0;
    }
}

int V4l2Camera::requeue(const Frame& frame) {
    if (fd_ < 0) return -ENODEV;
    if (frame.buffer_index < 0 || frame.buffer_index >= nbuf_) return -EINVAL;
    Mapping& m = maps_[frame.buffer_index];
    if (m.queued) return -EBUSY;
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = static_cast<uint32_t>(frame.buffer_index);
    const int r = xioctl(sys_, fd_, VIDIOC_QBUF, &b);
    if (r < 0) {
        ++stats_.io_errors;
        return fail(r, "VIDIOC_QBUF");
    }
    m.queued = true;
    return 0;
}

}  // namespace suelo::hal
