// The kernel test's camera check (tests/kernel/run.sh, inside the VM): the
// firmware's V4L2 backend (hal/linux/v4l2_camera) behind its watchdog
// (drivers/camera_watchdog), on vivid's HDMI capture, fed a recorded
// dataset's frames through vivid's video output (tests/kernel/vivid_loop.h).
//   kt_camera DATASET CAPTURE_DEVICE OUTPUT_DEVICE
//   kt_camera --feed SECONDS [--once HOLD_S REPEAT] DATASET CAPTURE_DEVICE OUTPUT_DEVICE
// The second form only feeds the loop, for `suelo run` on the capture node;
// with --once, the first frame for HOLD_S seconds, then the dataset once,
// each frame REPEAT times (LoopFeeder::play_once), then its last frame.
// Prints "KT: pass|fail camera-<check> ..." lines and every captured frame
// as "KT: frame <phase> <id> <sequence> <timestamp_ns> <exact>".
#include <turbojpeg.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <unistd.h>

#include "drivers/camera_watchdog.h"
#include "hal/linux/clock_linux.h"
#include "hal/linux/sys.h"
#include "hal/linux/v4l2_camera.h"
#include "tests/kernel/vivid_loop.h"

namespace suelo::kt {
namespace {

using Frames = std::vector<std::vector<uint8_t>>;

void report(bool ok, const char* check, const std::string& detail) {
    std::printf("KT: %s camera-%s %s\n", ok ? "pass" : "fail", check, detail.c_str());
    std::fflush(stdout);
}

// The dataset's frames (EuRoC layout, JPEG) decoded to 640x480 grey.
bool load_frames(const std::string& root, Frames& out, std::string& error) {
    std::ifstream index(root + "/mav0/cam0/data.csv");
    if (!index) return error = root + "/mav0/cam0/data.csv: cannot open", false;
    tjhandle tj = tjInitDecompress();
    std::string line;
    while (std::getline(index, line)) {
        if (line.empty() || line[0] == '#') continue;
        const std::string path = root + "/mav0/cam0/data/" + line.substr(line.find(',') + 1);
        std::ifstream f(path, std::ios::binary);
        std::vector<unsigned char> jpeg((std::istreambuf_iterator<char>(f)), {});
        std::vector<uint8_t> grey(kFrameBytes);
        if (jpeg.empty() || tjDecompress2(tj, jpeg.data(), jpeg.size(), grey.data(), kWidth, 0,
                                          kHeight, TJPF_GRAY, 0) != 0) {
            error = path + ": cannot decode";
            tjDestroy(tj);
            return false;
        }
        out.push_back(std::move(grey));
    }
    tjDestroy(tj);
    if (out.empty()) error = root + ": no frames";
    return !out.empty();
}

struct Phase {
    int frames = 0, no_id = 0, inexact = 0, repeats = 0, skipped = 0, backwards = 0;
    // The driver's sequence numbers: the frames it made (first..last) and the
    // gaps between the ones dequeued (frames it dropped for want of a buffer).
    bool have_seq = false;
    uint32_t first_seq = 0, last_seq = 0, seq_gaps = 0, seq_repeats = 0;
    uint32_t first_id = 0, last_id = 0;
    hal::TimeNs first_t = 0, last_t = 0;
};

// Whether the captured frame is the fed one, byte for byte.
bool exact(const hal::Frame& f, const Frames& frames, uint32_t id) {
    std::vector<uint8_t> want = frames[id % frames.size()];
    stamp_id(want.data(), id);
    for (int y = 0; y < kHeight; ++y)
        if (std::memcmp(f.data + y * f.stride, want.data() + y * kWidth, kWidth) != 0) return false;
    return true;
}

void account(const hal::Frame& f, const Frames& frames, const char* name, Phase& p) {
    uint32_t id = 0;
    const bool have = read_id(f.data, id);
    const bool same = have && exact(f, frames, id);
    std::printf("KT: frame %s %ld %u %lld %d\n", name, have ? static_cast<long>(id) : -1L,
                f.sequence, static_cast<long long>(f.timestamp), same ? 1 : 0);
    const int32_t step = static_cast<int32_t>(f.sequence - p.last_seq);
    if (p.have_seq && step > 1) p.seq_gaps += static_cast<uint32_t>(step - 1);
    if (p.have_seq && step <= 0) ++p.seq_repeats;
    if (!p.have_seq) p.first_seq = f.sequence;
    p.have_seq = true;
    p.last_seq = f.sequence;
    // vivid's own test pattern: the output was not streaming yet.
    if (!have) return void(++p.no_id);
    if (!same) ++p.inexact;
    if (p.frames > 0) {
        if (id == p.last_id) ++p.repeats;
        if (id > p.last_id + 1) p.skipped += static_cast<int>(id - p.last_id - 1);
        if (id < p.last_id || f.timestamp <= p.last_t) ++p.backwards;
    } else {
        p.first_id = id;
        p.first_t = f.timestamp;
    }
    ++p.frames;
    p.last_id = id;
    p.last_t = f.timestamp;
}

// Frames through the watchdog until `want` frames or `limit_ns` have gone.
Phase capture(drivers::CameraWatchdog& cam, hal::Clock& clock, const Frames& frames,
              const char* name, int want, hal::TimeNs limit_ns) {
    Phase p;
    const hal::TimeNs end = clock.now() + limit_ns;
    while (p.frames < want && clock.now() < end) {
        hal::Frame f;
        if (cam.dequeue(f, 100 * hal::kNsPerMs) != 0) continue;
        account(f, frames, name, p);
        cam.requeue(f);
    }
    return p;
}

std::string describe(const Phase& p) {
    const double span = static_cast<double>(p.last_t - p.first_t) * 1e-9;
    char s[300];
    std::snprintf(s, sizeof s,
                  "frames=%d ids=%u..%u repeats=%d skipped=%d no_id=%d inexact=%d backwards=%d "
                  "rate=%.2fHz sequence=%u..%u gaps=%u repeated=%u",
                  p.frames, p.first_id, p.last_id, p.repeats, p.skipped, p.no_id, p.inexact,
                  p.backwards, p.frames > 1 && span > 0 ? (p.frames - 1) / span : 0.0, p.first_seq,
                  p.last_seq, p.seq_gaps, p.seq_repeats);
    return s;
}

int disconnect(const std::string& device) {
    const int fd = ::open(device.c_str(), O_RDWR | O_CLOEXEC);
    if (fd < 0) return -errno;
    const int r = set_control_by_name(fd, "Disconnect", 0);
    ::close(fd);
    return r;
}

}  // namespace
}  // namespace suelo::kt

namespace suelo::kt {
namespace {

// Streams, then disconnects vivid and checks the watchdog gets it back.
int check(const Frames& frames, const std::string& cap_dev, const std::string& out_dev) {
    hal::LinuxClock clock;
    hal::V4l2Settings vs;
    vs.device = cap_dev;
    hal::V4l2Camera v4l2(hal::linux_sys(), vs, clock);
    drivers::CameraWatchdog cam(v4l2, clock);
    if (const int r = cam.start(); r < 0) {
        report(false, "start", cam.last_error());
        return 1;
    }
    report(v4l2.format() == hal::PixelFormat::kGrey8, "format",
           "GREY expected; granted fps " + std::to_string(v4l2.frame_rate()) + ", " +
               std::to_string(v4l2.buffer_count()) + " buffers");
    const Phase before = capture(cam, clock, frames, "before", 120, 4 * hal::kNsPerSec);
    const hal::CaptureStats s1 = v4l2.stats();
    report(
        before.frames >= 100 && before.no_id == 0 && before.inexact == 0 && before.backwards == 0,
        "stream", describe(before));
    // Every frame the driver made is accounted for: dequeued, or counted as
    // dropped by the backend exactly where its sequence number is missing.
    const uint32_t made = before.last_seq - before.first_seq + 1;
    report(s1.dropped == before.seq_gaps && s1.repeated == before.seq_repeats &&
               s1.frames == static_cast<uint64_t>(before.frames) &&
               made == before.frames + before.seq_gaps - before.seq_repeats &&
               s1.error_buffers == 0 && s1.restamped == 0,
           "sequence",
           "driver made " + std::to_string(made) + ": dequeued=" + std::to_string(s1.frames) +
               " counted dropped=" + std::to_string(s1.dropped) + " (gaps " +
               std::to_string(before.seq_gaps) + ") repeated=" + std::to_string(s1.repeated) +
               " error_buffers=" + std::to_string(s1.error_buffers) +
               " restamped=" + std::to_string(s1.restamped));
    const int r = disconnect(cap_dev);
    report(r == 0, "disconnect-control", r == 0 ? "set" : std::strerror(-r));
    const Phase after = capture(cam, clock, frames, "after", 60, 8 * hal::kNsPerSec);
    const drivers::CameraHealth h = cam.health();
    report(h.device_errors >= 1 && h.reopens >= 1 && after.frames >= 30 && after.inexact == 0,
           "watchdog-reconnect",
           "device_errors=" + std::to_string(h.device_errors) +
               " reopens=" + std::to_string(h.reopens) + " timeouts=" + std::to_string(h.timeouts) +
               " open_failures=" + std::to_string(h.open_failures) + " after: " + describe(after));
    (void)out_dev;
    cam.stop();
    return 0;
}

}  // namespace
}  // namespace suelo::kt

int main(int argc, char** argv) {
    using namespace suelo::kt;
    double feed_s = 0, hold_s = -1;
    int repeat = 1;
    if (argc >= 6 && std::strcmp(argv[1], "--feed") == 0) {
        feed_s = std::atof(argv[2]);
        argv += 2;
        argc -= 2;
    }
    if (feed_s > 0 && argc == 7 && std::strcmp(argv[1], "--once") == 0) {
        hold_s = std::atof(argv[2]);
        repeat = std::atoi(argv[3]);
        argv += 3;
        argc -= 3;
    }
    if (argc != 4) {
        std::fprintf(stderr,
                     "usage: kt_camera [--feed SECONDS [--once HOLD_S REPEAT]] DATASET "
                     "CAPTURE_DEVICE OUTPUT_DEVICE\n");
        return 2;
    }
    Frames frames;
    std::string error;
    double rate = 0;
    if (!load_frames(argv[1], frames, error) || setup_capture(argv[2], rate, error) < 0) {
        report(false, "setup", error);
        return 1;
    }
    LoopFeeder feeder(argv[3], frames);
    if (hold_s >= 0) feeder.play_once(static_cast<uint32_t>(hold_s * rate + 0.5), repeat);
    if (feeder.open(error) < 0) {
        report(false, "setup", error);
        return 1;
    }
    char detail[120];
    std::snprintf(detail, sizeof detail, "%zu dataset frames looped, DV timings %.3f Hz",
                  frames.size(), rate);
    report(true, "setup", detail);
    std::atomic<bool> stop{false};
    std::thread feed([&] { feeder.run(stop); });
    if (feed_s > 0) std::this_thread::sleep_for(std::chrono::duration<double>(feed_s));
    const int rc = feed_s > 0 ? 0 : check(frames, argv[2], argv[3]);
    stop.store(true);
    feed.join();
    std::printf("KT: info camera fed %u frames, feeder reopened %u times\n", feeder.written(),
                feeder.reopens());
    return rc;
}
