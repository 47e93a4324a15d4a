// MAVLink 2: CRC, packing, signing, the parser's rejections, a randomized
// run against garbage and corrupted frames, and a cross-check of every field
// with node-mavlink, an independent third-party decoder.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "base/time.h"
#include "firmware/link/telemetry.h"
#include "protocol/mavlink.h"
#include "tests/support/cmocka.h"
#include "tests/support/dataset.h"
#include "tests/support/util.h"

using namespace suelo;
using namespace suelo::mavlink;

namespace {

SigningKey test_key() {
    SigningKey k;
    for (int i = 0; i < 32; ++i)
        k.secret[i] = static_cast<uint8_t>(i * 7 + 3);
    return k;
}

Odometry sample_odometry() {
    Odometry o;
    o.time_usec = 123456789012ull;
    o.x = 0.125f;
    o.y = -0.5f;
    o.z = 0.0f;
    o.q[0] = 0.9238795f;
    o.q[3] = 0.3826834f;
    o.pose_covariance[0] = 1e-6f;
    o.pose_covariance[20] = 2e-4f;
    o.reset_counter = 2;
    o.quality = 87;
    return o;
}

std::vector<Frame> parse_all(Parser& p, const uint8_t* data, size_t n) {
    std::vector<Frame> out;
    Frame f;
    for (size_t i = 0; i < n; ++i) {
        if (p.push(data[i], f)) out.push_back(f);
        while (p.next(f))
            out.push_back(f);
    }
    return out;
}

}  // namespace

static void test_crc_check_value(void**) {
    // CRC-16/MCRF4XX of "123456789" is 0x6F91 (the catalogued check value).
    const char* s = "123456789";
    assert_int_equal(crc_x25(reinterpret_cast<const uint8_t*>(s), 9), 0x6f91);
}

static void test_pack_and_parse_round_trip(void**) {
    uint8_t payload[kMaxPayload] = {}, frame[kMaxFrame];
    Heartbeat hb;
    const size_t n =
        pack(frame, sizeof frame, 7, 1, 191, 0, payload, encode_heartbeat(hb, payload));
    assert_int_equal(n, 10 + 9 + 2);
    assert_int_equal(frame[0], 0xfd);
    Parser p;
    auto got = parse_all(p, frame, n);
    assert_int_equal(got.size(), 1);
    assert_int_equal(got[0].msgid, 0);
    assert_int_equal(got[0].seq, 7);
    assert_int_equal(got[0].payload[4], 10);  // MAV_TYPE_GROUND_ROVER
    // ODOMETRY: 233 bytes; trailing zero bytes are cut on the wire.
    Odometry o = sample_odometry();
    o.quality = 0;
    o.estimator_type = 0;
    const size_t len = encode_odometry(o, payload);
    assert_int_equal(len, 233);
    const size_t m = pack(frame, sizeof frame, 8, 1, 191, 331, payload, len);
    assert_int_equal(m, 10 + 231 + 2);  // reset_counter = 2 is the last nonzero byte
    got = parse_all(p, frame, m);
    assert_int_equal(got.size(), 1);
    assert_int_equal(got[0].len, 231);
    assert_memory_equal(got[0].payload, payload, 233);                 // zero-extended back
    assert_int_equal(pack(frame, 20, 0, 1, 1, 331, payload, len), 0);  // does not fit
    assert_int_equal(pack(frame, sizeof frame, 0, 1, 1, 12345, payload, 4), 0);  // unknown id
}

static void test_signed_frames_and_rejections(void**) {
    const SigningKey key = test_key();
    SigningKey other = key;
    other.secret[5] ^= 1;
    uint8_t payload[kMaxPayload] = {}, frame[kMaxFrame];
    const uint8_t mc[11] = {0x10, 0x27, 0, 0, 0, 0, 0xe8, 0x03, 0, 0, 1};  // x 10000, r 1000
    std::memcpy(payload, mc, sizeof mc);
    const size_t n = pack(frame, sizeof frame, 1, 255, 190, 69, payload, 11, &key, 3, 1000);
    assert_int_equal(frame[2], kIncompatSigned);
    Parser robot(&key);
    auto got = parse_all(robot, frame, n);
    assert_int_equal(got.size(), 1);
    ManualControl m;
    assert_true(decode_manual_control(got[0].payload, 11, m));
    assert_int_equal(m.x, 10000);
    assert_int_equal(m.r, 1000);
    assert_int_equal(m.target, 1);
    assert_int_equal(got[0].link_id, 3);
    assert_int_equal(got[0].timestamp, 1000);
    // The same frame again: a replay.
    assert_int_equal(parse_all(robot, frame, n).size(), 0);
    assert_int_equal(robot.stats().replayed, 1);
    // Signed with another key.
    const size_t n2 = pack(frame, sizeof frame, 2, 255, 190, 69, payload, 11, &other, 3, 2000);
    assert_int_equal(parse_all(robot, frame, n2).size(), 0);
    assert_int_equal(robot.stats().bad_signature, 1);
    // Not signed at all.
    const size_t n3 = pack(frame, sizeof frame, 3, 255, 190, 69, payload, 11);
    assert_int_equal(parse_all(robot, frame, n3).size(), 0);
    assert_int_equal(robot.stats().unsigned_rejected, 1);
    // A flipped bit in the payload: the CRC catches it before the signature.
    const size_t n4 = pack(frame, sizeof frame, 4, 255, 190, 69, payload, 11, &key, 3, 3000);
    frame[12] ^= 0x40;
    assert_int_equal(parse_all(robot, frame, n4).size(), 0);
    assert_int_equal(robot.stats().bad_crc, 1);
    frame[12] ^= 0x40;
    assert_int_equal(parse_all(robot, frame, n4).size(), 1);  // newer timestamp: accepted
}

static void test_randomized_streams_never_confuse_the_parser(void**) {
    // Garbage, truncated and bit-flipped frames interleaved with good ones:
    // every good frame is found, nothing bad is accepted, nothing crashes
    // (this also runs under ASan+UBSan).
    const SigningKey key = test_key();
    std::mt19937 rng(1234);
    Parser robot(&key);
    uint8_t payload[kMaxPayload] = {}, frame[kMaxFrame];
    std::vector<uint8_t> stream;
    int good = 0;
    uint64_t ts = 1;
    for (int round = 0; round < 3000; ++round) {
        const int kind = static_cast<int>(rng() % 4);
        for (int i = 0; i < 11; ++i)
            payload[i] = static_cast<uint8_t>(rng());
        const size_t n = pack(frame, sizeof frame, static_cast<uint8_t>(round), 255, 190, 69,
                              payload, 11, &key, 0, ts++);
        if (kind == 0) {  // a good frame
            stream.insert(stream.end(), frame, frame + n);
            ++good;
        } else if (kind == 1) {  // random bytes, sometimes with a fake start marker
            const int len = static_cast<int>(rng() % 40);
            for (int i = 0; i < len; ++i)
                stream.push_back(static_cast<uint8_t>(rng()));
            if (rng() % 2) stream.push_back(kStx);
        } else if (kind == 2) {  // a frame with one flipped bit (not in STX)
            frame[1 + rng() % (n - 1)] ^= static_cast<uint8_t>(1u << (rng() % 8));
            stream.insert(stream.end(), frame, frame + n);
        } else {  // a truncated frame
            stream.insert(stream.end(), frame, frame + rng() % n);
        }
    }
    // A good frame at the end flushes any partial state.
    const size_t n = pack(frame, sizeof frame, 0, 255, 190, 69, payload, 11, &key, 0, ts++);
    stream.insert(stream.end(), frame, frame + n);
    ++good;
    const auto got = parse_all(robot, stream.data(), stream.size());
    // Every good frame is found again behind the garbage; nothing else is
    // accepted.
    for (const auto& f : got)
        assert_int_equal(f.msgid, 69);
    assert_int_equal(static_cast<int>(got.size()), good);
    const ParserStats& s = robot.stats();
    assert_true(s.bad_crc + s.bad_length + s.unknown_message + s.bad_flags + s.bad_signature +
                    s.replayed >
                0);
    std::printf(
        "# %zu of %d good frames accepted among %zu bytes; crc %llu, length %llu, "
        "unknown %llu, flags %llu, signature %llu, replayed %llu\n",
        got.size(), good, stream.size(), (unsigned long long)s.bad_crc,
        (unsigned long long)s.bad_length, (unsigned long long)s.unknown_message,
        (unsigned long long)s.bad_flags, (unsigned long long)s.bad_signature,
        (unsigned long long)s.replayed);
}

namespace {

// Runs `node ARGS` and returns its output; the test fails if node does.
std::string run_node(const std::string& args) {
    const std::string cmd = "node " + args + " 2>&1";
    FILE* p = popen(cmd.c_str(), "r");
    assert_non_null(p);
    std::string out;
    char buf[4096];
    size_t got;
    while ((got = std::fread(buf, 1, sizeof buf, p)) > 0)
        out.append(buf, got);
    assert_int_equal(pclose(p), 0);
    return out;
}

}  // namespace

static void test_node_mavlink_decodes_every_field(void**) {
    const char* dir = std::getenv("SUELO_NODE_DIR");
    assert_non_null(dir);  // tests/run.sh sets it; make test installs node-mavlink there
    test::TempDir tmp;
    const SigningKey key = test_key();
    uint8_t payload[kMaxPayload] = {}, frame[kMaxFrame];
    std::string bytes;
    Heartbeat hb;
    size_t n = pack(frame, sizeof frame, 5, 1, 191, 0, payload, encode_heartbeat(hb, payload));
    bytes.append(reinterpret_cast<char*>(frame), n);
    std::memset(payload, 0, sizeof payload);
    const Odometry o = sample_odometry();
    n = pack(frame, sizeof frame, 6, 1, 191, 331, payload, encode_odometry(o, payload), &key, 9,
             424242);
    bytes.append(reinterpret_cast<char*>(frame), n);
    const char* text = "status imu=100.0Hz frame=90.1Hz drops=3";
    n = pack(frame, sizeof frame, 7, 1, 191, 253, payload,
             encode_statustext(kSeverityWarning, text, std::strlen(text), 77, 2, payload));
    bytes.append(reinterpret_cast<char*>(frame), n);
    FILE* f = std::fopen(tmp.file("frames.bin").c_str(), "wb");
    std::fwrite(bytes.data(), 1, bytes.size(), f);
    std::fclose(f);
    char hex[65];
    for (int i = 0; i < 32; ++i)
        std::snprintf(hex + 2 * i, 3, "%02x", key.secret[i]);
    const std::string out =
        run_node(std::string(dir) + "/mavlink_check.js " + tmp.file("frames.bin") + " " + hex);
    std::printf("# node-mavlink:\n%s", out.c_str());
    using test::contains;
    assert_true(contains(out, "\"done\":true,\"count\":3,\"crcErrors\":0"));
    // HEARTBEAT, unsigned.
    assert_true(contains(out, "\"msgid\":0,\"seq\":5,\"sysid\":1,\"compid\":191,\"signed\":false"));
    assert_true(contains(out, "\"type\":10"));
    assert_true(contains(out, "\"autopilot\":8"));
    assert_true(contains(out, "\"systemStatus\":4"));
    assert_true(contains(out, "\"mavlinkVersion\":3"));
    // ODOMETRY, signed: node-mavlink checks the signature with the key.
    assert_true(contains(out,
                         "\"msgid\":331,\"seq\":6,\"sysid\":1,\"compid\":191,\"signed\":true,"
                         "\"signatureOk\":true,\"linkId\":9,\"timestamp\":424242"));
    assert_true(contains(out, "\"timeUsec\":123456789012"));
    assert_true(contains(out, "\"x\":0.125"));
    assert_true(contains(out, "\"y\":-0.5"));
    assert_true(contains(out, "\"resetCounter\":2"));
    assert_true(contains(out, "\"estimatorType\":3"));
    assert_true(contains(out, "\"quality\":87"));
    assert_true(contains(out, "\"frameId\":21"));
    // STATUSTEXT, one chunk of a longer status.
    assert_true(contains(out, "\"msgid\":253,\"seq\":7"));
    assert_true(contains(out,
                         "\"severity\":4,\"text\":\"status imu=100.0Hz frame=90.1Hz "
                         "drops=3\",\"id\":77,\"chunkSeq\":2"));
}

// The same, on what the firmware's Telemetry actually sends for a pose, a
// heartbeat and a status (captured from its serial output).
static void test_node_mavlink_decodes_the_telemetry_stream(void**) {
    const char* dir = std::getenv("SUELO_NODE_DIR");
    assert_non_null(dir);
    test::TempDir tmp;
    struct Capture final : hal::ByteStream {
        ssize_t read(uint8_t*, size_t) override { return 0; }
        ssize_t write(const uint8_t* b, size_t n) override {
            bytes.append(reinterpret_cast<const char*>(b), n);
            return static_cast<ssize_t>(n);
        }
        std::string bytes;
    } port;
    TelemetryParams tp;
    tp.serial_format = StreamFormat::kMavlink;
    tp.sysid = 7;
    Telemetry tel(tp, nullptr, &port);
    fusion::PoseSample p;
    p.t = 2 * kNsPerSec;
    tel.pose(p);
    p.t = 2 * kNsPerSec + 50 * kNsPerMs;
    p.x = 0.25;
    p.y = -0.125;
    p.z = 0.0;
    p.yaw = 0.5;
    p.qw = std::cos(0.25);
    p.qz = std::sin(0.25);
    p.inliers = 48;
    p.valid_increment = true;
    p.vx = 5.0;  // the estimator's
    p.vy = -2.5;
    p.yaw_rate = 10.0;
    tel.reset();
    tel.pose(p);
    tel.heartbeat(false);
    tel.status("frames=1234 cam=ok calib=done and a long tail to need two chunks", 6);
    tel.flush();
    test::write_file(tmp.file("tel.bin"), port.bytes);
    const std::string out = run_node(std::string(dir) + "/mavlink_check.js " + tmp.file("tel.bin"));
    std::printf("# node-mavlink:\n%s", out.c_str());
    using test::contains;
    assert_true(contains(out, "\"done\":true,\"count\":5,\"crcErrors\":0"));
    assert_true(contains(out, "\"msgid\":331,\"seq\":1,\"sysid\":7,\"compid\":197"));
    assert_true(contains(out, "\"timeUsec\":2050000,\"x\":0.25,\"y\":-0.125,\"z\":0"));
    assert_true(contains(out, "\"vx\":5,\"vy\":-2.5,\"vz\":0"));
    assert_true(contains(out, "\"yawspeed\":10"));
    assert_true(contains(out, "\"frameId\":21,\"childFrameId\":21"));
    assert_true(contains(out, "\"poseCovariance\":[null,0"));  // NaN: unknown
    assert_true(contains(out, "\"resetCounter\":1,\"estimatorType\":3,\"quality\":75"));
    assert_true(contains(out, "\"systemStatus\":5"));  // not healthy: CRITICAL
    assert_true(contains(out,
                         "\"text\":\"frames=1234 cam=ok calib=done and a long tail to n\""
                         ",\"id\":1,\"chunkSeq\":0"));
    assert_true(contains(out, "\"text\":\"eed two chunks\",\"id\":1,\"chunkSeq\":1"));
}

// A pose with the floor map's estimate: a second ODOMETRY (estimator
// VISION, the map's own reset_counter, unknown covariance and velocities)
// after the odometry's, and the M line after the P line.
static void test_telemetry_sends_the_map_pose(void**) {
    struct Capture final : hal::ByteStream {
        ssize_t read(uint8_t*, size_t) override { return 0; }
        ssize_t write(const uint8_t* b, size_t n) override {
            bytes.append(reinterpret_cast<const char*>(b), n);
            return static_cast<ssize_t>(n);
        }
        std::string bytes;
    };
    fusion::PoseSample p;
    p.t = 2 * kNsPerSec + 50 * kNsPerMs;
    p.x = 0.25;
    p.inliers = 48;
    p.valid_increment = true;
    p.mapped = true;
    p.map_x = 0.1;
    p.map_y = -0.2;
    p.map_yaw = 0.5;
    p.map_resets = 3;
    TelemetryParams tp;
    tp.serial_format = StreamFormat::kMavlink;
    Capture bin;
    Telemetry tel(tp, nullptr, &bin);
    tel.pose(p);
    tel.flush();
    Parser parser;
    const auto frames =
        parse_all(parser, reinterpret_cast<const uint8_t*>(bin.bytes.data()), bin.bytes.size());
    assert_int_equal(frames.size(), 2);
    Odometry odo, map;
    decode_odometry(frames[0].payload, odo);
    decode_odometry(frames[1].payload, map);
    assert_int_equal(odo.estimator_type, kEstimatorVio);
    assert_int_equal(map.estimator_type, kEstimatorVision);
    assert_float_equal(map.x, 0.1f, 1e-7);
    assert_float_equal(map.y, -0.2f, 1e-7);
    assert_float_equal(map.q[3], std::sin(0.25), 1e-6);
    assert_int_equal(map.reset_counter, 3);
    assert_int_equal(map.quality, odo.quality);
    assert_true(std::isnan(map.pose_covariance[0]) && std::isnan(odo.pose_covariance[0]));
    assert_true(std::isnan(map.vx) && std::isnan(map.yawspeed));
    tp.serial_format = StreamFormat::kText;
    Capture text;
    Telemetry lines(tp, nullptr, &text);
    lines.pose(p);
    lines.flush();
    assert_true(test::contains(text.bytes, "\nM 2.050000 0.100000 -0.200000 28.648 3\n"));
    p.mapped = false;  // without a map: the P line alone
    Capture plain;
    Telemetry no_map(tp, nullptr, &plain);
    no_map.pose(p);
    no_map.flush();
    assert_false(test::contains(plain.bytes, "M "));
}

// The station reads ODOMETRY and STATUSTEXT through these decoders: every
// field must come back from the wire as it went out.
static void test_decoders_invert_the_encoders(void**) {
    Odometry o;
    o.time_usec = 0x0102030405060708ull;
    o.x = 1.5f;
    o.y = -2.25f;
    o.z = 0.125f;
    o.q[0] = 0.5f;
    o.q[1] = -0.5f;
    o.q[2] = 0.25f;
    o.q[3] = -0.75f;
    o.vx = 3;
    o.vy = 4;
    o.vz = 5;
    o.rollspeed = 6;
    o.pitchspeed = 7;
    o.yawspeed = -8;
    for (int i = 0; i < 21; ++i) {
        o.pose_covariance[i] = static_cast<float>(i);
        o.velocity_covariance[i] = static_cast<float>(-i);
    }
    o.frame_id = 20;
    o.child_frame_id = 12;
    o.reset_counter = 9;
    o.estimator_type = 4;
    o.quality = -7;
    uint8_t payload[kMaxPayload] = {};
    assert_int_equal(encode_odometry(o, payload), 233);
    Odometry d;
    decode_odometry(payload, d);
    assert_true(d.time_usec == o.time_usec);
    assert_true(d.x == o.x && d.y == o.y && d.z == o.z);
    for (int i = 0; i < 4; ++i)
        assert_true(d.q[i] == o.q[i]);
    assert_true(d.vx == 3 && d.vy == 4 && d.vz == 5);
    assert_true(d.rollspeed == 6 && d.pitchspeed == 7 && d.yawspeed == -8);
    for (int i = 0; i < 21; ++i)
        assert_true(d.pose_covariance[i] == i && d.velocity_covariance[i] == -i);
    assert_int_equal(d.frame_id, 20);
    assert_int_equal(d.child_frame_id, 12);
    assert_int_equal(d.reset_counter, 9);
    assert_int_equal(d.estimator_type, 4);
    assert_int_equal(d.quality, -7);

    uint8_t st[kMaxPayload] = {};
    const char text[] = "t=1.0 imu=100.0Hz frames=12";
    assert_int_equal(encode_statustext(kSeverityWarning, text, sizeof text - 1, 0x1234, 3, st), 54);
    StatusText s;
    decode_statustext(st, s);
    assert_int_equal(s.severity, kSeverityWarning);
    assert_string_equal(s.text, text);
    assert_int_equal(s.len, sizeof text - 1);
    assert_int_equal(s.id, 0x1234);
    assert_int_equal(s.chunk_seq, 3);
    // A full chunk has no terminator on the wire.
    const std::string full(kStatusTextLen + 5, 'x');
    encode_statustext(kSeverityInfo, full.data(), full.size(), 1, 0, st);
    decode_statustext(st, s);
    assert_int_equal(s.len, kStatusTextLen);
    assert_int_equal(std::strlen(s.text), kStatusTextLen);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_crc_check_value),
        cmocka_unit_test(test_pack_and_parse_round_trip),
        cmocka_unit_test(test_decoders_invert_the_encoders),
        cmocka_unit_test(test_telemetry_sends_the_map_pose),
        cmocka_unit_test(test_signed_frames_and_rejections),
        cmocka_unit_test(test_randomized_streams_never_confuse_the_parser),
        cmocka_unit_test(test_node_mavlink_decodes_every_field),
        cmocka_unit_test(test_node_mavlink_decodes_the_telemetry_stream),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
