#include "hal/fake/fake_v4l2.h"

#include <linux/videodev2.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace suelo::hal {
namespace {

constexpr uint32_t kPageSize = 4096;

uint32_t frame_size(uint32_t fourcc, uint32_t w, uint32_t h) {
    if (fourcc == V4L2_PIX_FMT_YUYV) return w * h * 2;
    return w * h;  // GREY; uvcvideo sizes MJPEG buffers like this too
}

}  // namespace

FakeV4l2Device::FakeV4l2Device() : FakeV4l2Device(Options{}) {}

FakeV4l2Device::FakeV4l2Device(Options options) : opt_(std::move(options)) {
    if (opt_.formats.empty()) opt_.formats = {V4L2_PIX_FMT_MJPEG, V4L2_PIX_FMT_YUYV};
    if (opt_.controls.empty())
        opt_.controls = {V4L2_CID_EXPOSURE_AUTO, V4L2_CID_EXPOSURE_ABSOLUTE, V4L2_CID_GAIN};
    pixelformat_ = opt_.formats[0];
    width_ = opt_.max_width;
    height_ = opt_.max_height;
}

void FakeV4l2Device::fail_next(unsigned long request, int count, int err) {
    failures_[request] = {count, err};
}

size_t FakeV4l2Device::queued() const {
    return queue_.size();
}

int FakeV4l2Device::ioctl(unsigned long request, void* arg) {
    if (unplugged_) return -ENODEV;
    auto f = failures_.find(request);
    if (f != failures_.end() && f->second.first > 0) {
        --f->second.first;
        return f->second.second;
    }
    return handle(request, arg);
}

int FakeV4l2Device::handle(unsigned long request, void* arg) {
    switch (request) {
        case VIDIOC_QUERYCAP:
            return query_cap(arg);
        case VIDIOC_ENUM_FMT:
            return enum_format(arg);
        case VIDIOC_S_FMT:
        case VIDIOC_G_FMT:
            return format(request, arg);
        case VIDIOC_S_PARM:
            return set_param(arg);
        case VIDIOC_S_CTRL:
            return set_control(arg);
        case VIDIOC_REQBUFS:
            return request_buffers(arg);
        case VIDIOC_QUERYBUF:
            return query_buffer(arg);
        case VIDIOC_QBUF:
            return queue_buffer(arg);
        case VIDIOC_DQBUF:
            return dequeue_buffer(arg);
        case VIDIOC_STREAMON:
            return stream_on(arg);
        case VIDIOC_STREAMOFF:
            return stream_off(arg);
        default:
            return -ENOTTY;
    }
}

int FakeV4l2Device::query_cap(void* arg) {
    auto* c = static_cast<v4l2_capability*>(arg);
    std::memset(c, 0, sizeof *c);
    std::strcpy(reinterpret_cast<char*>(c->driver), "uvcvideo");
    std::strcpy(reinterpret_cast<char*>(c->card), "Fake OV7251");
    c->device_caps = V4L2_CAP_VIDEO_CAPTURE | (opt_.streaming_cap ? V4L2_CAP_STREAMING : 0);
    c->capabilities = c->device_caps | V4L2_CAP_DEVICE_CAPS;
    return 0;
}

int FakeV4l2Device::enum_format(void* arg) {
    auto* d = static_cast<v4l2_fmtdesc*>(arg);
    if (d->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || d->index >= opt_.formats.size()) return -EINVAL;
    d->pixelformat = opt_.formats[d->index];
    return 0;
}

int FakeV4l2Device::format(unsigned long request, void* arg) {
    auto* fmt = static_cast<v4l2_format*>(arg);
    if (fmt->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return -EINVAL;
    if (request == VIDIOC_S_FMT) {
        if (streaming_ || !buffers_.empty()) return -EBUSY;
        const uint32_t want = fmt->fmt.pix.pixelformat;
        // Like uvcvideo: an unknown format becomes the first one, the
        // size the nearest the device has (here: at most the maximum).
        pixelformat_ =
            std::find(opt_.formats.begin(), opt_.formats.end(), want) != opt_.formats.end()
                ? want
                : opt_.formats[0];
        width_ = std::min(fmt->fmt.pix.width, opt_.max_width);
        height_ = std::min(fmt->fmt.pix.height, opt_.max_height);
    }
    v4l2_pix_format& p = fmt->fmt.pix;
    p.pixelformat = pixelformat_;
    p.width = width_;
    p.height = height_;
    p.field = V4L2_FIELD_NONE;
    p.bytesperline = pixelformat_ == V4L2_PIX_FMT_MJPEG
                         ? 0
                         : width_ * (pixelformat_ == V4L2_PIX_FMT_YUYV ? 2 : 1);
    p.sizeimage = frame_size(pixelformat_, width_, height_);
    return 0;
}

int FakeV4l2Device::set_param(void* arg) {
    auto* p = static_cast<v4l2_streamparm*>(arg);
    if (p->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return -EINVAL;
    v4l2_captureparm& c = p->parm.capture;
    if (opt_.can_set_fps) {
        const v4l2_fract t = c.timeperframe;
        if (t.numerator && t.denominator)
            fps_ = std::min(opt_.max_fps, t.denominator / t.numerator);
        c.capability = V4L2_CAP_TIMEPERFRAME;
    } else {
        c.capability = 0;
    }
    c.timeperframe.numerator = 1;
    c.timeperframe.denominator = fps_;
    return 0;
}

int FakeV4l2Device::set_control(void* arg) {
    auto* c = static_cast<v4l2_control*>(arg);
    if (std::find(opt_.controls.begin(), opt_.controls.end(), c->id) == opt_.controls.end())
        return -EINVAL;
    control_values_[c->id] = c->value;
    return 0;
}

int FakeV4l2Device::request_buffers(void* arg) {
    auto* r = static_cast<v4l2_requestbuffers*>(arg);
    if (r->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || r->memory != V4L2_MEMORY_MMAP) return -EINVAL;
    if (streaming_) return -EBUSY;
    free_buffers();
    r->count = std::min(r->count, opt_.max_buffers);
    const uint32_t size =
        (frame_size(pixelformat_, width_, height_) + kPageSize - 1) / kPageSize * kPageSize;
    buffers_.resize(r->count);
    for (auto& b : buffers_)
        b.memory.assign(size, 0);
    return 0;
}

int FakeV4l2Device::query_buffer(void* arg) {
    auto* b = static_cast<v4l2_buffer*>(arg);
    if (b->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || b->index >= buffers_.size()) return -EINVAL;
    b->length = static_cast<uint32_t>(buffers_[b->index].memory.size());
    b->m.offset = b->index * b->length;
    return 0;
}

int FakeV4l2Device::queue_buffer(void* arg) {
    auto* b = static_cast<v4l2_buffer*>(arg);
    if (b->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || b->memory != V4L2_MEMORY_MMAP ||
        b->index >= buffers_.size())
        return -EINVAL;
    Buffer& buf = buffers_[b->index];
    if (buf.state != State::kUser) return -EINVAL;  // already queued
    buf.state = State::kQueued;
    queue_.push_back(b->index);
    return 0;
}

int FakeV4l2Device::dequeue_buffer(void* arg) {
    auto* b = static_cast<v4l2_buffer*>(arg);
    if (b->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || b->memory != V4L2_MEMORY_MMAP) return -EINVAL;
    if (!streaming_) return -EINVAL;
    if (done_.empty()) return -EAGAIN;  // opened O_NONBLOCK
    const uint32_t i = done_.front();
    done_.pop_front();
    Buffer& buf = buffers_[i];
    buf.state = State::kUser;
    b->index = i;
    b->bytesused = buf.bytesused;
    b->sequence = buf.sequence;
    b->flags = buf.flags | opt_.timestamp_flags;
    b->length = static_cast<uint32_t>(buf.memory.size());
    b->timestamp.tv_sec = static_cast<time_t>(buf.timestamp / kNsPerSec);
    b->timestamp.tv_usec = static_cast<suseconds_t>(buf.timestamp % kNsPerSec / kNsPerUs);
    return 0;
}

int FakeV4l2Device::stream_on(void* arg) {
    if (*static_cast<int*>(arg) != V4L2_BUF_TYPE_VIDEO_CAPTURE || buffers_.empty()) return -EINVAL;
    if (!streaming_) sequence_ = 0;
    streaming_ = true;
    return 0;
}

int FakeV4l2Device::stream_off(void* arg) {
    if (*static_cast<int*>(arg) != V4L2_BUF_TYPE_VIDEO_CAPTURE) return -EINVAL;
    // Every buffer goes back to the application, filled or not.
    streaming_ = false;
    queue_.clear();
    done_.clear();
    for (auto& b : buffers_)
        b.state = State::kUser;
    return 0;
}

void FakeV4l2Device::free_buffers() {
    buffers_.clear();
    queue_.clear();
    done_.clear();
}

void* FakeV4l2Device::mmap(size_t len, off_t offset) {
    for (auto& b : buffers_) {
        const size_t size = b.memory.size();
        if (size && static_cast<size_t>(offset) == static_cast<size_t>(&b - buffers_.data()) * size)
            return len <= size ? b.memory.data() : MAP_FAILED;
    }
    return MAP_FAILED;
}

short FakeV4l2Device::poll_events(short events) {
    if (unplugged_) return POLLERR | POLLHUP;
    if (!streaming_) return POLLERR;  // as vb2 reports a queue that is not streaming
    return done_.empty() ? 0 : static_cast<short>(events & POLLIN);
}

void FakeV4l2Device::closed() {
    // The kernel stops streaming and frees the buffers of a closed file
    // (the mappings stay valid until munmap; here they are the vectors).
    streaming_ = false;
    queue_.clear();
    done_.clear();
    if (!unplugged_) buffers_.clear();
}

int FakeV4l2Device::deliver(const uint8_t* data, size_t len, TimeNs t, bool error_flag) {
    if (!streaming_ || unplugged_) return -1;
    if (repeat_sequence_ && sequence_ > 0) --sequence_;
    repeat_sequence_ = false;
    const uint32_t seq = sequence_++;
    if (queue_.empty()) {
        ++dropped_;
        return -1;
    }
    const uint32_t i = queue_.front();
    queue_.pop_front();
    Buffer& b = buffers_[i];
    const size_t n = std::min(len, b.memory.size());
    std::memcpy(b.memory.data(), data, n);
    b.bytesused = static_cast<uint32_t>(n);
    b.sequence = seq;
    b.flags = error_flag ? V4L2_BUF_FLAG_ERROR : 0;
    b.timestamp = t;
    b.state = State::kDone;
    done_.push_back(i);
    return static_cast<int>(i);
}

}  // namespace suelo::hal
