#include "tests/kernel/vivid_loop.h"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <thread>

namespace suelo::kt {
namespace {

constexpr uint8_t kMagic[4] = {'S', 'U', 'E', 'L'};
constexpr int kHdmiInput = 3;   // vivid's inputs: webcam, TV, S-Video, HDMI 0
constexpr int kHdmiOutput = 1;  // vivid's outputs: S-Video, HDMI 0
constexpr int kOsdTextNone = 2;
constexpr uint32_t kOutputBuffers = 4;

int xioctl(int fd, unsigned long request, void* arg) {
    int r;
    do {
        r = ioctl(fd, request, arg);
    } while (r < 0 && errno == EINTR);
    return r < 0 ? -errno : r;
}

// 640x480, 800x500 total at 36 MHz: exactly 90 Hz, the robot's rate; as CVT
// with reduced blanking (hsync +, vsync -) and as plain CVT (hsync -,
// vsync +). vivid accepts a custom timing that its CVT detection re-derives.
v4l2_dv_timings loop_timings(bool reduced) {
    v4l2_dv_timings t{};
    t.type = V4L2_DV_BT_656_1120;
    v4l2_bt_timings& bt = t.bt;
    bt.width = kWidth;
    bt.height = kHeight;
    bt.pixelclock = 36000000;
    bt.hfrontporch = reduced ? 48 : 16;
    bt.hsync = reduced ? 32 : 64;
    bt.hbackporch = 80;
    bt.vfrontporch = 3;
    bt.vsync = 4;  // CVT's code for 4:3
    bt.vbackporch = 13;
    bt.polarities = reduced ? V4L2_DV_HSYNC_POS_POL : V4L2_DV_VSYNC_POS_POL;
    bt.standards = V4L2_DV_BT_STD_CVT;
    bt.flags = reduced ? V4L2_DV_FL_REDUCED_BLANKING : 0;
    return t;
}

// The fastest 640x480 timing the device lists (85 Hz on vivid).
bool fastest_listed(int fd, v4l2_dv_timings& best) {
    bool found = false;
    for (uint32_t i = 0; i < 256; ++i) {
        v4l2_enum_dv_timings e{};
        e.index = i;
        if (ioctl(fd, VIDIOC_ENUM_DV_TIMINGS, &e) < 0) break;
        const v4l2_bt_timings& bt = e.timings.bt;
        if (bt.width != kWidth || bt.height != kHeight || bt.interlaced) continue;
        if (!found || bt.pixelclock > best.bt.pixelclock) best = e.timings;
        found = true;
    }
    return found;
}

double rate_hz(const v4l2_bt_timings& bt) {
    const double total = static_cast<double>(V4L2_DV_BT_FRAME_WIDTH(&bt)) *
                         static_cast<double>(V4L2_DV_BT_FRAME_HEIGHT(&bt));
    return total > 0 ? static_cast<double>(bt.pixelclock) / total : 0.0;
}

int step(int r, const char* what, std::string& error) {
    if (r < 0) error = std::string(what) + ": " + std::strerror(-r);
    return r;
}

// The 90 Hz timing if the driver takes one of its forms, else the fastest
// it lists; what was set is read back into `rate`.
int set_timings(int fd, double& rate, std::string& error) {
    int r = -EINVAL;
    for (bool reduced : {true, false}) {
        v4l2_dv_timings t = loop_timings(reduced);
        if ((r = xioctl(fd, VIDIOC_S_DV_TIMINGS, &t)) == 0) break;
    }
    v4l2_dv_timings t{};
    if (r < 0 && fastest_listed(fd, t)) r = xioctl(fd, VIDIOC_S_DV_TIMINGS, &t);
    if (r == 0) r = xioctl(fd, VIDIOC_G_DV_TIMINGS, &t);
    if (r == 0) rate = rate_hz(t.bt);
    return step(r, "VIDIOC_S_DV_TIMINGS", error);
}

int set_output_format(int fd, std::string& error) {
    int output = kHdmiOutput;
    double rate = 0;
    int r = step(xioctl(fd, VIDIOC_S_OUTPUT, &output), "VIDIOC_S_OUTPUT 1", error);
    if (r == 0) r = set_timings(fd, rate, error);
    if (r < 0) return r;
    v4l2_format f{};
    f.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
    f.fmt.pix.width = kWidth;
    f.fmt.pix.height = kHeight;
    f.fmt.pix.pixelformat = V4L2_PIX_FMT_GREY;
    f.fmt.pix.field = V4L2_FIELD_NONE;
    r = step(xioctl(fd, VIDIOC_S_FMT, &f), "output VIDIOC_S_FMT GREY", error);
    if (r == 0 && (f.fmt.pix.pixelformat != V4L2_PIX_FMT_GREY || f.fmt.pix.width != kWidth ||
                   f.fmt.pix.height != kHeight)) {
        error = "output VIDIOC_S_FMT: the driver changed GREY 640x480";
        return -EINVAL;
    }
    return r;
}

}  // namespace

void stamp_id(uint8_t* grey, uint32_t id) {
    for (int i = 0; i < 4; ++i) {
        grey[i] = static_cast<uint8_t>(id >> (8 * i));
        grey[4 + i] = kMagic[i];
    }
}

bool read_id(const uint8_t* grey, uint32_t& id) {
    if (std::memcmp(grey + 4, kMagic, 4) != 0) return false;
    id = 0;
    for (int i = 0; i < 4; ++i)
        id |= static_cast<uint32_t>(grey[i]) << (8 * i);
    return true;
}

int set_control_by_name(int fd, const char* name, int value) {
    v4l2_queryctrl q{};
    q.id = V4L2_CTRL_FLAG_NEXT_CTRL;
    while (xioctl(fd, VIDIOC_QUERYCTRL, &q) == 0) {
        if (std::strcmp(reinterpret_cast<const char*>(q.name), name) == 0) {
            v4l2_control c{q.id, value};
            return xioctl(fd, VIDIOC_S_CTRL, &c);
        }
        q.id |= V4L2_CTRL_FLAG_NEXT_CTRL;
    }
    return -ENOENT;
}

int setup_capture(const std::string& device, double& rate, std::string& error) {
    const int fd = ::open(device.c_str(), O_RDWR | O_CLOEXEC);
    if (fd < 0) return step(-errno, ("open " + device).c_str(), error);
    int input = kHdmiInput;
    int r = step(xioctl(fd, VIDIOC_S_INPUT, &input), "VIDIOC_S_INPUT 3", error);
    if (r == 0) r = set_timings(fd, rate, error);
    if (r == 0) r = step(set_control_by_name(fd, "Loop Video", 1), "control Loop Video", error);
    if (r == 0)
        r = step(set_control_by_name(fd, "OSD Text Mode", kOsdTextNone), "control OSD Text Mode",
                 error);
    ::close(fd);
    return r;
}

LoopFeeder::LoopFeeder(std::string device, const std::vector<std::vector<uint8_t>>& frames)
    : device_(std::move(device)), frames_(frames) {}

LoopFeeder::~LoopFeeder() {
    close();
}

int LoopFeeder::open(std::string& error) {
    close();
    fd_ = ::open(device_.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
    if (fd_ < 0) return step(-errno, ("open " + device_).c_str(), error);
    int r = set_output_format(fd_, error);
    if (r == 0) r = map_and_queue(error);
    int type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
    if (r == 0) r = step(xioctl(fd_, VIDIOC_STREAMON, &type), "output VIDIOC_STREAMON", error);
    if (r < 0) close();
    return r;
}

int LoopFeeder::map_and_queue(std::string& error) {
    v4l2_requestbuffers req{};
    req.count = kOutputBuffers;
    req.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
    req.memory = V4L2_MEMORY_MMAP;
    int r = step(xioctl(fd_, VIDIOC_REQBUFS, &req), "output VIDIOC_REQBUFS", error);
    for (uint32_t i = 0; r == 0 && i < req.count; ++i) {
        v4l2_buffer b{};
        b.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
        b.memory = V4L2_MEMORY_MMAP;
        b.index = i;
        if ((r = step(xioctl(fd_, VIDIOC_QUERYBUF, &b), "output VIDIOC_QUERYBUF", error)) < 0)
            break;
        void* p = mmap(nullptr, b.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, b.m.offset);
        if (p == MAP_FAILED) return step(-errno, "mmap of an output buffer", error);
        buffers_.push_back({p, b.length});
        r = step(queue(i), "output VIDIOC_QBUF", error);
    }
    return r;
}

// The dataset frame that frame `id` out shows.
size_t LoopFeeder::content(uint32_t id) const {
    if (!once_) return id % frames_.size();
    if (id < hold_first_) return 0;
    return std::min<size_t>((id - hold_first_) / repeat_, frames_.size() - 1);
}

int LoopFeeder::queue(uint32_t index) {
    const uint32_t id = next_id_.load();
    Buffer& buf = buffers_[index];
    const std::vector<uint8_t>& src = frames_[content(id)];
    std::memcpy(buf.addr, src.data(), std::min(buf.length, src.size()));
    stamp_id(static_cast<uint8_t*>(buf.addr), id);
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = index;
    b.bytesused = static_cast<uint32_t>(kFrameBytes);
    b.field = V4L2_FIELD_NONE;
    const int r = xioctl(fd_, VIDIOC_QBUF, &b);
    if (r == 0) next_id_.store(id + 1);
    return r;
}

// One frame out: wait for the driver to hand a buffer back, refill it.
int LoopFeeder::feed_one() {
    pollfd p{fd_, POLLOUT, 0};
    int r = poll(&p, 1, 200);
    if (r < 0) return errno == EINTR ? 0 : -errno;
    if (r == 0) return 0;
    if (p.revents & (POLLERR | POLLHUP)) return -ENODEV;
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
    b.memory = V4L2_MEMORY_MMAP;
    r = xioctl(fd_, VIDIOC_DQBUF, &b);
    if (r == -EAGAIN) return 0;
    if (r < 0) return r;
    return queue(b.index);
}

void LoopFeeder::run(const std::atomic<bool>& stop) {
    while (!stop.load()) {
        if (fd_ >= 0 && feed_one() == 0) continue;
        // A disconnect: every handle must go before vivid comes back.
        close();
        std::string error;
        while (!stop.load() && open(error) < 0)
            std::this_thread::sleep_for(std::chrono::milliseconds(50));
        if (fd_ >= 0) reopens_.fetch_add(1);
    }
    close();
}

void LoopFeeder::close() {
    if (fd_ < 0) return;
    int type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
    xioctl(fd_, VIDIOC_STREAMOFF, &type);
    for (Buffer& b : buffers_)
        munmap(b.addr, b.length);
    buffers_.clear();
    ::close(fd_);
    fd_ = -1;
}

}  // namespace suelo::kt
