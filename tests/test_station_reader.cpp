// The station's reading of the robot's stream, fed with what the firmware's
// own Telemetry sends: MAVLink, text, both at once (each pose and status
// once), serial bytes in odd chunks, cut and corrupt datagrams.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "firmware/link/telemetry.h"
#include "station/robot_address.h"
#include "station/telemetry_reader.h"
#include "tests/support/cmocka.h"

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

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_mavlink_text_and_both_give_each_pose_once),
        cmocka_unit_test(test_quality_says_lost_and_bridged),
        cmocka_unit_test(test_serial_bytes_in_any_chunks),
        cmocka_unit_test(test_bad_input_is_dropped),
        cmocka_unit_test(test_a_nan_time_is_dropped),
        cmocka_unit_test(test_spoofed_datagrams_do_not_redirect_commands),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
