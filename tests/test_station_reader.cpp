// The station's reading of the robot's stream, fed with what the firmware's
// own Telemetry sends: MAVLink, text, both at once (each pose and status
// once), serial bytes in odd chunks, cut and corrupt datagrams. And what
// else it reads from outside, without a socket: the page's frames, which
// origins may open its WebSocket, when it drives, the mosaic file.
#include <sys/stat.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "app/laptop/png_writer.h"
#include "firmware/link/telemetry.h"
#include "station/drive_control.h"
#include "station/mosaic_file.h"
#include "station/origin_policy.h"
#include "station/page_message.h"
#include "station/robot_address.h"
#include "station/telemetry_reader.h"
#include "tests/support/cmocka.h"
#include "tests/support/dataset.h"
#include "tests/support/util.h"

using namespace suelo;
using station::Pose;
using station::TelemetryReader;

namespace {

// Captures the robot's datagrams, or its serial bytes.
struct Wire final : hal::Datagram, hal::ByteStream {
    ssize_t send(const uint8_t* b, size_t n) override {
        datagrams.emplace_back(b, b + n);
        return static_cast<ssize_t>(n);
    }
    ssize_t receive(uint8_t*, size_t, hal::Endpoint*) override { return -EAGAIN; }
    ssize_t read(uint8_t*, size_t) override { return 0; }
    ssize_t write(const uint8_t* b, size_t n) override {
        bytes.insert(bytes.end(), b, b + n);
        return static_cast<ssize_t>(n);
    }
    std::vector<std::vector<uint8_t>> datagrams;
    std::vector<uint8_t> bytes;
};

struct Seen final : TelemetryReader::Sink {
    void pose(const Pose& p) override { poses.push_back(p); }
    void status(const std::string& s) override { statuses.push_back(s); }
    void heartbeat() override { ++heartbeats; }
    std::vector<Pose> poses;
    std::vector<std::string> statuses;
    int heartbeats = 0;
};

bool test_is_odometry(const std::vector<uint8_t>& d) {
    return d.size() > 9 && d[0] == mavlink::kStx && d[7] == (331 & 0xff) && d[8] == (331 >> 8);
}

fusion::PoseSample robot_pose(int i) {
    fusion::PoseSample p;
    p.t = hal::kNsPerSec + i * 50 * hal::kNsPerMs;
    p.x = 0.01 * i;
    p.y = -0.002 * i;
    p.yaw = 0.05 * i;
    p.qz = std::sin(p.yaw / 2);
    p.qw = std::cos(p.yaw / 2);
    p.inliers = 32;
    p.valid_increment = true;
    return p;
}

const char* kStatus =
    "t=1.000 imu=100.0Hz/p99=70us/ovr=0/miss=0 frame=90.0Hz/p99=900us/ovr=0/miss=0 frames=90 "
    "skipped=0 calib=done cam=ok";

// Sends 10 poses, a heartbeat and a status in the given formats, and feeds
// the datagrams to a reader 10 ms apart.
Seen run_udp(StreamFormat fmt) {
    Wire wire;
    TelemetryParams tp;
    tp.udp_format = fmt;
    Telemetry tel(tp, &wire, nullptr);
    for (int i = 0; i < 10; ++i)
        tel.pose(robot_pose(i));
    tel.heartbeat(true);
    tel.status(kStatus, 6);
    Seen seen;
    TelemetryReader reader(seen);
    hal::TimeNs now = 0;
    for (const auto& d : wire.datagrams)
        reader.datagram(d.data(), d.size(), now += 10 * hal::kNsPerMs);
    return seen;
}

void check_poses(const Seen& s) {
    assert_int_equal(s.poses.size(), 10);
    for (int i = 0; i < 10; ++i) {
        const Pose& p = s.poses[i];
        assert_float_equal(p.t, 1.0 + 0.05 * i, 1e-6);
        assert_float_equal(p.x, 0.01 * i, 1e-6);
        assert_float_equal(p.y, -0.002 * i, 1e-6);
        assert_float_equal(p.yaw, 0.05 * i * 180 / M_PI, 1e-3);
        assert_int_equal(p.quality, 50);  // 32 of 64 patches
    }
}

}  // namespace

static void test_mavlink_text_and_both_give_each_pose_once(void**) {
    for (StreamFormat f : {StreamFormat::kMavlink, StreamFormat::kText, StreamFormat::kBoth}) {
        const Seen s = run_udp(f);
        check_poses(s);
        assert_int_equal(s.statuses.size(), 1);
        assert_string_equal(s.statuses[0].c_str(), kStatus);  // STATUSTEXT chunks joined
        assert_int_equal(s.heartbeats, f == StreamFormat::kText ? 0 : 1);
    }
}

static void test_quality_says_lost_and_bridged(void**) {
    // ODOMETRY.quality and the text line: a measured pose its inliers'
    // share, a pose the motion model bridged (a stall) 1, a lost frame -1.
    for (StreamFormat f : {StreamFormat::kMavlink, StreamFormat::kText}) {
        Wire wire;
        TelemetryParams tp;
        tp.udp_format = f;
        Telemetry tel(tp, &wire, nullptr);
        fusion::PoseSample p = robot_pose(0);
        tel.pose(p);
        p = robot_pose(1);
        p.valid_increment = false;
        p.flags = fusion::kPosePredicted;
        tel.pose(p);
        p = robot_pose(2);
        p.valid_increment = false;
        p.flags = fusion::kPoseLost;
        tel.pose(p);
        Seen seen;
        TelemetryReader reader(seen);
        hal::TimeNs now = 0;
        for (const auto& d : wire.datagrams)
            reader.datagram(d.data(), d.size(), now += 10 * hal::kNsPerMs);
        assert_int_equal(seen.poses.size(), 3);
        assert_int_equal(seen.poses[0].quality, 50);
        assert_int_equal(seen.poses[1].quality, 1);
        assert_int_equal(seen.poses[2].quality, -1);
    }
}

static void test_serial_bytes_in_any_chunks(void**) {
    for (StreamFormat f : {StreamFormat::kMavlink, StreamFormat::kText, StreamFormat::kBoth}) {
        Wire wire;
        TelemetryParams tp;
        tp.serial_format = f;
        Telemetry tel(tp, nullptr, &wire);
        for (int i = 0; i < 10; ++i)
            tel.pose(robot_pose(i));
        tel.status(kStatus, 6);
        tel.flush();
        Seen seen;
        TelemetryReader reader(seen);
        // 7-byte chunks: frames and lines cross every boundary.
        for (size_t k = 0; k < wire.bytes.size(); k += 7)
            reader.serial(wire.bytes.data() + k, std::min<size_t>(7, wire.bytes.size() - k),
                          static_cast<hal::TimeNs>(k) * hal::kNsPerUs);
        check_poses(seen);
        assert_int_equal(seen.statuses.size(), 1);
        assert_string_equal(seen.statuses[0].c_str(), kStatus);
    }
}

static void test_bad_input_is_dropped(void**) {
    Wire wire;
    TelemetryParams tp;
    tp.udp_format = StreamFormat::kMavlink;
    Telemetry tel(tp, &wire, nullptr);
    for (int i = 0; i < 3; ++i)
        tel.pose(robot_pose(i));
    Seen seen;
    TelemetryReader reader(seen);
    auto& d0 = wire.datagrams[0];
    std::vector<uint8_t> cut(d0.begin(), d0.begin() + 40);  // truncated
    reader.datagram(cut.data(), cut.size(), 1);
    std::vector<uint8_t> flipped = wire.datagrams[1];
    flipped[20] ^= 0x40;  // bad CRC
    reader.datagram(flipped.data(), flipped.size(), 2);
    const char junk[] = "P not a pose\nX 1 2 3\n";
    reader.datagram(reinterpret_cast<const uint8_t*>(junk), sizeof junk - 1, 3);
    assert_int_equal(seen.poses.size(), 0);
    reader.datagram(wire.datagrams[2].data(), wire.datagrams[2].size(), 4);
    reader.datagram(wire.datagrams[1].data(), wire.datagrams[1].size(), 5);  // older: dropped
    assert_int_equal(seen.poses.size(), 1);
    assert_float_equal(seen.poses[0].x, 0.02, 1e-6);
    assert_int_equal(reader.duplicates(), 1);
    assert_true(reader.mavlink_stats().bad_crc >= 1);
    assert_true(reader.mavlink_stats().truncated >= 1);
}

// Found by fuzzing (tests/fuzz/found/telemetry_reader/nan-time): a pose with
// a NaN time passed the ordering filter and reset it, so the next pose got
// through whatever its time.
static void test_a_nan_time_is_dropped(void**) {
    Seen seen;
    TelemetryReader reader(seen);
    auto line = [&](const char* text, hal::TimeNs now) {
        reader.datagram(reinterpret_cast<const uint8_t*>(text), std::strlen(text), now);
    };
    line("P 5.0 0.1 0 0 0 0 0 50\n", 1);
    line("P nan 0.2 0 0 0 0 0 50\n", 2);
    line("P 4.0 0.3 0 0 0 0 0 50\n", 3);  // older than 5.0: dropped
    line("P 6.0 0.4 0 0 0 0 0 50\n", 4);
    assert_int_equal(seen.poses.size(), 2);
    assert_float_equal(seen.poses[1].x, 0.4, 1e-9);
    assert_int_equal(reader.invalid(), 1);
    assert_int_equal(reader.duplicates(), 1);
}

// Issue 13.14: the station sent its signed commands to whoever sent it the
// last datagram, so a 1-byte spoof at 500/s captured them. The address is
// learned only from the robot's own MAVLink frames (CRC-checked, its system
// id and component), then kept: spoofed datagrams, even CRC-valid ones, do
// not move it, and are not read as telemetry.
static void test_spoofed_datagrams_do_not_redirect_commands(void**) {
    const hal::Endpoint robot{0x0a000002, 14555}, spoofer{0x0a000063, 40000};
    station::RobotAddress where(1);
    // What the robot really sends (the firmware's Telemetry), MAVLink and text.
    Wire wire;
    TelemetryParams tp;
    tp.udp_format = StreamFormat::kBoth;
    Telemetry tel(tp, &wire, nullptr);
    tel.pose(robot_pose(0));
    tel.heartbeat(true);
    const uint8_t one = 'x';
    // Before any robot frame: text lines and junk teach nothing.
    assert_true(where.datagram(spoofer, &one, 1));
    assert_true(where.datagram(robot, wire.datagrams[1].data(), wire.datagrams[1].size()));
    assert_false(where.known());
    // A CRC-valid HEARTBEAT from another system or component teaches nothing.
    Wire other;
    TelemetryParams op;
    op.sysid = 2;
    Telemetry(op, &other, nullptr).heartbeat(true);
    op.sysid = 1;
    op.compid = 1;
    Telemetry(op, &other, nullptr).heartbeat(true);
    for (const auto& d : other.datagrams)
        assert_true(where.datagram(spoofer, d.data(), d.size()));
    assert_false(where.known());
    // The robot's ODOMETRY does.
    assert_true(test_is_odometry(wire.datagrams[0]));
    assert_true(where.datagram(robot, wire.datagrams[0].data(), wire.datagrams[0].size()));
    assert_true(where.known());
    assert_true(where.endpoint() == robot);
    // 500 one-byte spoofs and a forged, CRC-valid copy of the robot's own
    // heartbeat from elsewhere: the address stays, nothing of theirs is read.
    for (int i = 0; i < 500; ++i)
        assert_false(where.datagram(spoofer, &one, 1));
    assert_false(where.datagram(spoofer, wire.datagrams[2].data(), wire.datagrams[2].size()));
    assert_true(where.endpoint() == robot);
    assert_int_equal(where.foreign(), 501);
    assert_true(where.datagram(robot, wire.datagrams[2].data(), wire.datagrams[2].size()));
    // --robot: fixed from the start.
    station::RobotAddress fixed(1);
    fixed.fix(robot);
    assert_true(fixed.datagram(spoofer, wire.datagrams[0].data(), wire.datagrams[0].size()));
    assert_true(fixed.endpoint() == robot);
}

// Issue 24.3: `{"type":5}`, `"x":"1"`, `"x":null` and `"r":[1]` each
// aborted the station (an uncaught nlohmann type_error out of a
// libwebsockets callback). Each is refused, with its reason, never thrown.
static void test_page_frames_of_the_wrong_type_are_refused(void**) {
    struct Case {
        const char* frame;
        const char* reason;
    };
    const Case cases[] = {
        {R"({"type":5})", "no \"type\" string"},
        {R"({"type":"drive","x":"1","r":0})", "\"x\" is string, not a number"},
        {R"({"type":"drive","x":null,"r":0})", "\"x\" is null, not a number"},
        {R"({"type":"drive","x":0,"r":true})", "\"r\" is boolean, not a number"},
        {R"({"type":"drive","x":0})", "drive without \"r\""},
        {R"(["drive",1,0])", "not an object"},
        {R"({"type":"fly"})", "unknown type"},
        {R"({"type":"stop","x":1})", "unknown key \"x\""},
    };
    for (const Case& c : cases) {
        station::PageCommand cmd;
        std::string why;
        assert_false(station::parse_page_message(c.frame, std::strlen(c.frame), cmd, why));
        std::printf("# %s: %s\n", c.frame, why.c_str());
        assert_true(test::contains(why, c.reason));
    }
    // `"r":[1]` is a nested value, refused before any type is looked at.
    const char* nested = R"({"type":"drive","x":0,"r":[1]})";
    station::PageCommand cmd;
    std::string why;
    assert_false(station::parse_page_message(nested, std::strlen(nested), cmd, why));
    assert_true(test::contains(why, "nested deeper than 1"));
    // What the page sends is read.
    const char* drive = R"({"type":"drive","x":0.5,"r":-1})";
    assert_true(station::parse_page_message(drive, std::strlen(drive), cmd, why));
    assert_true(cmd.kind == station::PageCommand::Kind::kDrive);
    assert_float_equal(cmd.x, 0.5, 0);
    assert_float_equal(cmd.r, -1, 0);
    assert_true(station::parse_page_message(R"({"type":"stop"})", 15, cmd, why));
    assert_true(cmd.kind == station::PageCommand::Kind::kStop);
}

// Drive axes are finite fractions in [-1, 1] (not clamped: a page that
// sends 1000 is not the station's page), and the text is bounded.
static void test_page_frames_out_of_range_or_too_deep_are_refused(void**) {
    const std::string cases[] = {
        R"({"type":"drive","x":1.001,"r":0})",
        R"({"type":"drive","x":0,"r":-1000})",
        R"({"type":"drive","x":1e400,"r":0})",  // inf to strtod
        R"({"type":"drive","x":NaN,"r":0})",
        std::string(3000000, '['),
        std::string(500, '[') + std::string(500, ']'),
        R"({"type":"drive","x":0,"r":0)",  // cut
    };
    for (const std::string& c : cases) {
        station::PageCommand cmd;
        cmd.x = 0.25;
        std::string why;
        assert_false(station::parse_page_message(c.data(), c.size(), cmd, why));
        assert_false(why.empty());
        assert_float_equal(cmd.x, 0.25, 0);  // untouched
    }
    assert_int_equal(station::manual_control_axis(0.5), 500);
    assert_int_equal(station::manual_control_axis(-1), -1000);
    assert_int_equal(station::manual_control_axis(NAN), 0);
}

// Issue 24.3: a page from http://evil.example opened the drive WebSocket.
// Only the origins the station serves its page on, and --allow-origin's.
static void test_only_the_stations_own_origin_may_connect(void**) {
    station::OriginPolicy loopback;
    loopback.add_served("127.0.0.1", 8080);
    assert_true(loopback.accepts("http://127.0.0.1:8080"));
    assert_true(loopback.accepts("http://localhost:8080"));
    for (const char* foreign :
         {"http://evil.example", "http://evil.example:8080", "http://127.0.0.1:8081",
          "http://127.0.0.1", "https://127.0.0.1:8080", "http://127.0.0.1:8080.evil.example",
          "http://127.0.0.1:8080@evil.example", "null", "", "file://"})
        assert_false(loopback.accepts(foreign));
    assert_false(loopback.accepts(nullptr));  // no Origin header
    // On another address: that one only.
    station::OriginPolicy lan;
    lan.add_served("192.168.1.5", 80);
    assert_true(lan.accepts("http://192.168.1.5"));  // browsers leave out the default port
    assert_false(lan.accepts("http://localhost"));
    // --allow-origin.
    std::string error;
    assert_true(lan.allow("http://Laptop.lan:9000/", error));
    assert_true(lan.accepts("http://laptop.lan:9000"));
    assert_false(lan.accepts("http://laptop.lan"));
    for (const char* bad : {"laptop.lan", "ftp://laptop.lan", "http://", "http://a:0",
                            "http://a:99999", "http://a/path", "*"}) {
        assert_false(lan.allow(bad, error));
        assert_true(test::contains(error, "is not an origin"));
    }
}

// What goes out while a page drives: refreshed commands at 10 Hz, and when
// the page goes away, zeros for a second, then nothing.
static void test_driving_stops_when_the_page_disconnects(void**) {
    using station::DriveControl;
    const hal::TimeNs ms = hal::kNsPerMs;
    DriveControl drive;
    station::PageCommand fwd;
    fwd.kind = station::PageCommand::Kind::kDrive;
    fwd.x = 0.5;
    // Not a page (never opened): dropped, nothing sent.
    int16_t x = 0, r = 0;
    assert_false(drive.command(7, fwd, 10 * hal::kNsPerSec));
    assert_false(drive.due(10 * hal::kNsPerSec, x, r));
    drive.opened(1);
    hal::TimeNs t = 10 * hal::kNsPerSec;
    int sent = 0;
    for (; t < 10 * hal::kNsPerSec + 500 * ms; t += 10 * ms) {
        if ((t / ms) % 100 == 0) assert_true(drive.command(1, fwd, t));
        if (drive.due(t, x, r)) ++sent, assert_int_equal(x, 500);
    }
    assert_int_equal(sent, 5);
    drive.closed(1, t);
    assert_true(drive.due(t, x, r));  // at once, not at the next 100 ms
    assert_int_equal(x, 0);
    const hal::TimeNs gone = t;
    int zeros = 1, late = 0;
    for (t += 10 * ms; t < gone + 3 * hal::kNsPerSec; t += 10 * ms) {
        if (!drive.due(t, x, r)) continue;
        assert_int_equal(x, 0);
        ++zeros;
        if (t > gone + hal::kNsPerSec) ++late;
    }
    assert_int_equal(zeros, 10);
    assert_int_equal(late, 0);
    assert_false(drive.command(1, fwd, t));  // the closed page cannot drive
    assert_int_equal(drive.pages(), 0);
}

// A page that only watched leaves: nothing is sent. Two pages: the one
// that drives leaves, the other stays: the robot stops (nobody is left
// holding the control). A held motion not refreshed for 400 ms is released.
static void test_the_driving_page_leaving_or_falling_silent_stops(void**) {
    const hal::TimeNs ms = hal::kNsPerMs, t0 = 10 * hal::kNsPerSec;
    station::DriveControl drive;
    station::PageCommand turn;
    turn.kind = station::PageCommand::Kind::kDrive;
    turn.r = -0.25;
    int16_t x = 0, r = 0;
    drive.opened(3);  // a page that only watches comes and goes: nothing is sent
    drive.closed(3, t0 - 100 * ms);
    assert_false(drive.due(t0 - 100 * ms, x, r));
    drive.opened(1);
    drive.opened(2);
    assert_true(drive.command(1, turn, t0));
    assert_true(drive.due(t0, x, r));
    assert_int_equal(r, -250);
    drive.closed(1, t0 + 50 * ms);
    assert_false(drive.moving());
    assert_true(drive.due(t0 + 50 * ms, x, r));
    assert_int_equal(r, 0);
    assert_true(drive.command(2, turn, t0 + 2000 * ms));
    assert_true(drive.due(t0 + 2000 * ms, x, r));
    assert_true(drive.moving());
    assert_true(drive.due(t0 + 2401 * ms, x, r));  // released: a zero
    assert_false(drive.moving());
    assert_int_equal(r, 0);
}

namespace {

// A floor mosaic PNG as `suelo mosaic` writes it (libpng, the chunk before
// the image data), w x h grey, with `chunk` as its suelo-mosaic text.
std::string mosaic_png(int w, int h, const std::string& chunk) {
    char* buf = nullptr;
    size_t size = 0;
    FILE* f = open_memstream(&buf, &size);
    std::vector<uint8_t> rgb(static_cast<size_t>(w) * h * 3, 128);
    std::string error;
    assert_true(write_rgb_png(f, w, h, rgb.data(), {{"suelo-mosaic", chunk}}, error));
    std::fclose(f);
    std::string png(buf, size);
    std::free(buf);
    return png;
}

std::string placement(int w, int h, const char* m_per_px = "0.0001") {
    return std::string(R"({"top_x_m":0.01,"left_y_m":-0.02,"m_per_px":)") + m_per_px +
           ",\"width\":" + std::to_string(w) + ",\"height\":" + std::to_string(h) +
           R"(,"poses":"suelo"})";
}

// The PNG's chunks, to take apart and put back (CRCs made right again).
struct Chunk {
    std::string type, data;
};
std::vector<Chunk> chunks_of(const std::string& png) {
    std::vector<Chunk> out;
    for (size_t at = 8; at + 12 <= png.size();) {
        const uint32_t n = static_cast<uint32_t>(static_cast<uint8_t>(png[at])) << 24 |
                           static_cast<uint8_t>(png[at + 1]) << 16 |
                           static_cast<uint8_t>(png[at + 2]) << 8 |
                           static_cast<uint8_t>(png[at + 3]);
        out.push_back({png.substr(at + 4, 4), png.substr(at + 8, n)});
        at += 12 + n;
    }
    return out;
}
std::string be32(uint32_t v) {
    return {static_cast<char>(v >> 24), static_cast<char>(v >> 16), static_cast<char>(v >> 8),
            static_cast<char>(v)};
}
// The chunks as a PNG; the CRC of chunk `bad_crc` off by one bit.
std::string png_of(const std::vector<Chunk>& chunks, const char* bad_crc = "") {
    std::string png = "\x89PNG\r\n\x1a\n";
    for (const Chunk& c : chunks) {
        const std::string body = c.type + c.data;
        const uLong crc = crc32(0, reinterpret_cast<const Bytef*>(body.data()), body.size());
        png += be32(static_cast<uint32_t>(c.data.size())) + body +
               be32(static_cast<uint32_t>(crc ^ (c.type == bad_crc)));
    }
    return png;
}
std::string with_size(const std::string& png, uint32_t w, uint32_t h) {
    std::vector<Chunk> c = chunks_of(png);
    c[0].data.replace(0, 8, be32(w) + be32(h));
    return png_of(c);
}
std::string without(const std::string& png, const char* type) {
    std::vector<Chunk> c = chunks_of(png);
    c.erase(std::remove_if(c.begin(), c.end(), [&](const Chunk& k) { return k.type == type; }),
            c.end());
    return png_of(c);
}

// load_mosaic_file on `bytes`: "" when loaded, else the reason.
std::string mosaic_refusal(const test::TempDir& dir, const std::string& bytes) {
    const std::string path = dir.file("floor.png");
    test::write_file(path, bytes);
    station::MosaicFile m;
    std::string error;
    if (station::load_mosaic_file(path, m, error)) return "";
    std::printf("# %s\n", error.c_str());
    assert_true(error.rfind(path + ": ", 0) == 0);  // it names the file
    return error;
}

}  // namespace

// Issue 24.8: a chunk nesting JSON 3 M deep segfaulted the station at
// start; 50000 x 50000, 0 x 0, no IDAT, a bad CRC and m_per_px 5e-324 were
// served. Each is refused with its reason.
static void test_bad_mosaics_are_refused_with_the_reason(void**) {
    const test::TempDir dir;
    const std::string good = mosaic_png(40, 30, placement(40, 30));
    assert_string_equal(mosaic_refusal(dir, good).c_str(), "");
    station::MosaicFile m;
    std::string error;
    assert_true(station::load_mosaic_file(dir.file("floor.png"), m, error));
    assert_true(m.png == good);
    assert_string_equal(
        m.placement.c_str(),
        R"({"height":30,"left_y_m":-0.02,"m_per_px":0.0001,"top_x_m":0.01,"width":40})");
    struct Case {
        std::string bytes;
        const char* reason;
    };
    const Case cases[] = {
        {mosaic_png(40, 30, std::string(3000000, '[')),
         "not a valid PNG: tEXt: chunk data is too large"},
        {mosaic_png(40, 30, std::string(5000, '[')), "suelo-mosaic chunk longer than 4096 bytes"},
        {mosaic_png(40, 30, std::string(2000, '[')), "suelo-mosaic chunk: nested deeper than 1"},
        {with_size(good, 50000, 50000), "50000 x 50000 px, larger than 16384 x 16384"},
        {with_size(good, 0, 0), "not a valid PNG: Invalid IHDR data"},
        {without(good, "IDAT"), "not a valid PNG: IEND: out of place"},
        {with_size(good, 40, 60), "not a valid PNG: Not enough image data"},  // 30 rows of 60
        {png_of(chunks_of(good), "IDAT"), "not a valid PNG: IDAT: CRC error"},
        {png_of(chunks_of(good), "tEXt"), "not a valid PNG: tEXt: CRC error"},
        {mosaic_png(40, 30, placement(40, 30, "5e-324")),
         "\"m_per_px\" 4.94065646e-324 is outside 1e-06..1"},
        {mosaic_png(40, 30, placement(40, 30, "2")), "\"m_per_px\" 2 is outside"},
        {mosaic_png(40, 30, placement(40, 30, "\"0.0001\"")),
         "\"m_per_px\" is string, not a number"},
        {mosaic_png(40, 30, placement(41, 30)), "\"width\" is not the image's (40)"},
        {without(good, "tEXt"), "no \"suelo-mosaic\" text chunk"},
        {good.substr(0, good.size() - 30), "not a valid PNG"},
    };
    for (const Case& c : cases)
        assert_true(test::contains(mosaic_refusal(dir, c.bytes), c.reason));
}

// Only a regular file: a FIFO (which would block the start) and a
// directory are refused at once.
static void test_a_mosaic_that_is_no_regular_file_is_refused(void**) {
    const test::TempDir dir;
    station::MosaicFile m;
    std::string error;
    const std::string fifo = dir.file("fifo.png");
    assert_int_equal(mkfifo(fifo.c_str(), 0600), 0);
    assert_false(station::load_mosaic_file(fifo, m, error));
    assert_true(test::contains(error, fifo + ": not a regular file (a FIFO)"));
    assert_false(station::load_mosaic_file(dir.path(), m, error));
    assert_true(test::contains(error, dir.path() + ": not a regular file (a directory)"));
    assert_false(station::load_mosaic_file(dir.file("none.png"), m, error));
    assert_true(test::contains(error, "No such file"));
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_mavlink_text_and_both_give_each_pose_once),
        cmocka_unit_test(test_quality_says_lost_and_bridged),
        cmocka_unit_test(test_serial_bytes_in_any_chunks),
        cmocka_unit_test(test_bad_input_is_dropped),
        cmocka_unit_test(test_a_nan_time_is_dropped),
        cmocka_unit_test(test_spoofed_datagrams_do_not_redirect_commands),
        cmocka_unit_test(test_page_frames_of_the_wrong_type_are_refused),
        cmocka_unit_test(test_page_frames_out_of_range_or_too_deep_are_refused),
        cmocka_unit_test(test_only_the_stations_own_origin_may_connect),
        cmocka_unit_test(test_driving_stops_when_the_page_disconnects),
        cmocka_unit_test(test_the_driving_page_leaving_or_falling_silent_stops),
        cmocka_unit_test(test_bad_mosaics_are_refused_with_the_reason),
        cmocka_unit_test(test_a_mosaic_that_is_no_regular_file_is_refused),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
