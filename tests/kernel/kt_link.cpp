// The kernel test's serial check (tests/kernel/run.sh, inside the VM): the
// firmware's termios backend (hal/linux/serial_termios) on the USB ACM
// gadget's end, /dev/ttyGS0, and the station's end, /dev/ttyACM0 (cdc-acm
// on dummy_hcd), read raw here. Text pose lines, then MAVLink 2 ODOMETRY and
// HEARTBEAT frames, go out through the backend and are decoded at the other
// end (the format `serial_format = both` sends); bytes the other way too.
//   kt_link GADGET_TTY HOST_TTY
//   kt_link --listen HOST_TTY SECONDS
// The second form is the station's end while `suelo run` streams MAVLink on
// the gadget's: every ODOMETRY frame printed as "KT: odom TIME_US X Y YAW_DEG
// QUALITY", then a count.
#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "hal/linux/serial_termios.h"
#include "hal/linux/sys.h"
#include "protocol/mavlink.h"

namespace suelo::kt {
namespace {

constexpr int kLines = 100;
constexpr int kFrames = 100;

void report(bool ok, const char* check, const std::string& detail) {
    std::printf("KT: %s serial-%s %s\n", ok ? "pass" : "fail", check, detail.c_str());
    std::fflush(stdout);
}

int open_raw(const char* path) {
    const int fd = ::open(path, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) return -errno;
    termios t{};
    tcgetattr(fd, &t);
    cfmakeraw(&t);
    cfsetspeed(&t, B115200);
    tcsetattr(fd, TCSANOW, &t);
    return fd;
}

// Everything through the backend's non-blocking write, waiting while the
// link is full; false after 5 s without progress.
bool write_all(hal::ByteStream& s, const uint8_t* p, size_t n) {
    int idle = 0;
    while (n > 0 && idle < 500) {
        const ssize_t w = s.write(p, n);
        if (w < 0) return false;
        if (w == 0) {
            ++idle;
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
            continue;
        }
        idle = 0;
        p += w;
        n -= static_cast<size_t>(w);
    }
    return n == 0;
}

// What the station's end got within `limit_ms` of silence.
std::vector<uint8_t> drain(int fd, size_t want, int limit_ms) {
    std::vector<uint8_t> got;
    uint8_t buf[4096];
    while (got.size() < want) {
        pollfd p{fd, POLLIN, 0};
        if (poll(&p, 1, limit_ms) <= 0) break;
        const ssize_t r = ::read(fd, buf, sizeof buf);
        if (r <= 0) break;
        got.insert(got.end(), buf, buf + r);
    }
    return got;
}

std::string pose_line(int i) {
    char s[96];
    std::snprintf(s, sizeof s, "P %.3f %.4f %.4f 0.0000 0.00 0.00 %.2f 42\n", i * 0.05, i * 0.001,
                  -i * 0.002, i * 0.5);
    return s;
}

std::vector<uint8_t> frames_out() {
    std::vector<uint8_t> out;
    uint8_t payload[mavlink::kMaxPayload], frame[300];
    for (int i = 0; i < kFrames; ++i) {
        mavlink::Odometry o;
        o.time_usec = static_cast<uint64_t>(i) * 50000;
        o.x = static_cast<float>(i) * 0.001f;
        o.quality = static_cast<int8_t>(i % 100);
        size_t len = mavlink::encode_odometry(o, payload);
        if (i % 20 == 0) len = mavlink::encode_heartbeat(mavlink::Heartbeat{}, payload);
        const uint32_t id = i % 20 == 0 ? 0 : 331;
        const size_t n =
            mavlink::pack(frame, sizeof frame, static_cast<uint8_t>(i), 1, 197, id, payload, len);
        out.insert(out.end(), frame, frame + n);
    }
    return out;
}

// The text lines back, each one exactly as sent.
int count_lines(const std::vector<uint8_t>& got, size_t& used) {
    const std::string all(got.begin(), got.end());
    int good = 0;
    size_t at = 0;
    for (int i = 0; i < kLines; ++i) {
        const std::string want = pose_line(i);
        if (all.compare(at, want.size(), want) != 0) break;
        at += want.size();
        ++good;
    }
    used = at;
    return good;
}

// The frames back: CRC-valid, in order, the fields as sent.
int count_frames(const std::vector<uint8_t>& got, size_t from, uint64_t& bad_crc) {
    mavlink::Parser parser;
    mavlink::Frame f;
    int good = 0;
    for (size_t k = from; k < got.size(); ++k) {
        if (!parser.push(got[k], f)) continue;
        const int i = good;
        const bool hb = i % 20 == 0;
        mavlink::Odometry o;
        if (!hb) mavlink::decode_odometry(f.payload, o);
        const bool ok = f.seq == static_cast<uint8_t>(i) && f.sysid == 1 && f.compid == 197 &&
                        f.msgid == (hb ? 0u : 331u) &&
                        (hb || (std::fabs(o.x - static_cast<float>(i) * 0.001f) < 1e-9f &&
                                o.quality == i % 100));
        if (!ok) break;
        ++good;
    }
    bad_crc = parser.stats().bad_crc;
    return good;
}

int check(const char* gadget_tty, const char* host_tty) {
    hal::TermiosSerial serial(hal::linux_sys(), gadget_tty, 115200);
    if (const int r = serial.open(); r < 0) {
        report(false, "open", std::string(gadget_tty) + ": " + std::strerror(-r));
        return 1;
    }
    const int station = open_raw(host_tty);
    if (station < 0) {
        report(false, "open", std::string(host_tty) + ": " + std::strerror(-station));
        return 1;
    }
    std::string text;
    for (int i = 0; i < kLines; ++i)
        text += pose_line(i);
    const std::vector<uint8_t> bin = frames_out();
    std::vector<uint8_t> all(text.begin(), text.end());
    all.insert(all.end(), bin.begin(), bin.end());
    const bool sent = write_all(serial, all.data(), all.size());
    const std::vector<uint8_t> got = drain(station, all.size(), 2000);
    size_t used = 0;
    const int lines = count_lines(got, used);
    uint64_t bad_crc = 0;
    const int frames = count_frames(got, used, bad_crc);
    report(sent && lines == kLines, "text",
           std::to_string(lines) + "/" + std::to_string(kLines) + " pose lines, " +
               std::to_string(got.size()) + "/" + std::to_string(all.size()) + " bytes");
    report(sent && frames == kFrames && bad_crc == 0, "mavlink",
           std::to_string(frames) + "/" + std::to_string(kFrames) +
               " frames (HEARTBEAT, ODOMETRY)" + " bad_crc=" + std::to_string(bad_crc));
    // The other way: what the station sends reaches the firmware's read().
    const char hello[] = "drive?\n";
    const bool wrote = ::write(station, hello, sizeof hello - 1) == sizeof hello - 1;
    std::string back;
    for (int i = 0; i < 200 && back.size() < sizeof hello - 1; ++i) {
        uint8_t buf[64];
        const ssize_t r = serial.read(buf, sizeof buf);
        if (r > 0) back.append(reinterpret_cast<const char*>(buf), static_cast<size_t>(r));
        if (r <= 0) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    report(wrote && back == hello, "read",
           "station to firmware: " + std::to_string(back.size()) + " bytes" +
               (back == hello ? ", as sent" : ", not as sent"));
    ::close(station);
    return 0;
}

void print_odometry(const mavlink::Frame& f) {
    mavlink::Odometry o;
    mavlink::decode_odometry(f.payload, o);
    const double yaw = std::atan2(2.0 * (o.q[0] * o.q[3] + o.q[1] * o.q[2]),
                                  1.0 - 2.0 * (o.q[2] * o.q[2] + o.q[3] * o.q[3]));
    std::printf("KT: odom %llu %.6f %.6f %.4f %d\n", static_cast<unsigned long long>(o.time_usec),
                o.x, o.y, yaw * 180.0 / M_PI, o.quality);
}

// The station's end of a running firmware: what arrives in `seconds`.
int listen(const char* host_tty, double seconds) {
    const int fd = open_raw(host_tty);
    if (fd < 0) return report(false, "run-open", std::strerror(-fd)), 1;
    mavlink::Parser parser;
    mavlink::Frame f;
    uint64_t odometry = 0, heartbeats = 0, others = 0, bytes = 0;
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    uint8_t buf[4096];
    while (std::chrono::steady_clock::now() < end) {
        pollfd p{fd, POLLIN, 0};
        if (poll(&p, 1, 100) <= 0) continue;
        const ssize_t r = ::read(fd, buf, sizeof buf);
        for (ssize_t k = 0; k < r; ++k) {
            if (!parser.push(buf[k], f)) continue;
            if (f.msgid == 331)
                print_odometry(f), ++odometry;
            else if (f.msgid == 0)
                ++heartbeats;
            else
                ++others;
        }
        bytes += r > 0 ? static_cast<uint64_t>(r) : 0;
    }
    ::close(fd);
    char detail[160];
    std::snprintf(detail, sizeof detail,
                  "%llu ODOMETRY, %llu HEARTBEAT, %llu other frames in %llu bytes, bad_crc=%llu",
                  static_cast<unsigned long long>(odometry),
                  static_cast<unsigned long long>(heartbeats),
                  static_cast<unsigned long long>(others), static_cast<unsigned long long>(bytes),
                  static_cast<unsigned long long>(parser.stats().bad_crc));
    report(odometry > 0 && parser.stats().bad_crc == 0, "run-mavlink", detail);
    return 0;
}

}  // namespace
}  // namespace suelo::kt

int main(int argc, char** argv) {
    if (argc == 4 && std::strcmp(argv[1], "--listen") == 0)
        return suelo::kt::listen(argv[2], std::atof(argv[3]));
    if (argc != 3) {
        std::fprintf(stderr, "usage: kt_link GADGET_TTY HOST_TTY | --listen HOST_TTY SECONDS\n");
        return 2;
    }
    return suelo::kt::check(argv[1], argv[2]);
}
