#include "firmware/link/telemetry.h"

#include "base/rotation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

namespace suelo {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;
constexpr auto kRelaxed = std::memory_order_relaxed;

void roll_pitch(const fusion::PoseSample& p, double& roll, double& pitch) {
    const Quaternion q{p.qw, p.qx, p.qy, p.qz};
    roll = roll_of(q);
    pitch = pitch_of(q);
}

}  // namespace

bool parse_stream_format(const std::string& text, StreamFormat& out) {
    if (text == "mavlink")
        out = StreamFormat::kMavlink;
    else if (text == "text")
        out = StreamFormat::kText;
    else if (text == "both")
        out = StreamFormat::kBoth;
    else
        return false;
    return true;
}

size_t format_pose_line(const fusion::PoseSample& p, int quality, char* out, size_t cap) {
    double roll, pitch;
    roll_pitch(p, roll, pitch);
    const int n = std::snprintf(out, cap, "P %.6f %.6f %.6f %.6f %.3f %.3f %.3f %d\n",
                                1e-9 * static_cast<double>(p.t), p.x, p.y, p.z, roll * kRadToDeg,
                                pitch * kRadToDeg, p.yaw * kRadToDeg, quality);
    return n < 0 ? 0 : std::min(static_cast<size_t>(n), cap - 1);
}

size_t format_map_line(const fusion::PoseSample& p, char* out, size_t cap) {
    const int n =
        std::snprintf(out, cap, "M %.6f %.6f %.6f %.3f %d\n", 1e-9 * static_cast<double>(p.t),
                      p.map_x, p.map_y, p.map_yaw * kRadToDeg, p.map_resets);
    return n < 0 ? 0 : std::min(static_cast<size_t>(n), cap - 1);
}

Telemetry::Telemetry(const TelemetryParams& params, hal::Datagram* udp, hal::ByteStream* serial)
    : params_(params), udp_(udp), serial_(serial) {
    mavlink_ = route(StreamFormat::kMavlink);
    text_ = route(StreamFormat::kText);
}

Telemetry::Route Telemetry::route(StreamFormat want) const {
    auto carries = [&](StreamFormat f) { return f == StreamFormat::kBoth || f == want; };
    Route r;
    r.udp = udp_ && carries(params_.udp_format) ? udp_ : nullptr;
    r.serial = serial_ && carries(params_.serial_format);
    return r;
}

void Telemetry::serial_enqueue(const uint8_t* data, size_t len) {
    if (kSerialBuffer - serial_len_ < len) {  // whole messages or nothing
        stats_.serial_dropped.fetch_add(1, kRelaxed);
        return;
    }
    size_t tail = (serial_head_ + serial_len_) % kSerialBuffer;
    for (size_t done = 0; done < len;) {
        const size_t n = std::min(len - done, kSerialBuffer - tail);
        std::memcpy(serial_buf_ + tail, data + done, n);
        done += n;
        tail = (tail + n) % kSerialBuffer;
    }
    serial_len_ += len;
}

void Telemetry::flush() {
    while (serial_ && serial_len_ > 0) {
        const size_t n = std::min(serial_len_, kSerialBuffer - serial_head_);
        const ssize_t w = serial_->write(serial_buf_ + serial_head_, n);
        if (w <= 0) return;  // full (or failing: the port counts its errors); try next cycle
        serial_head_ = (serial_head_ + static_cast<size_t>(w)) % kSerialBuffer;
        serial_len_ -= static_cast<size_t>(w);
        stats_.serial_bytes.fetch_add(static_cast<uint64_t>(w), kRelaxed);
    }
}

void Telemetry::send_mavlink(const Route& to, uint32_t msgid, const uint8_t* payload, size_t len) {
    if (!to.any()) return;
    const size_t n = mavlink::pack(frame_, sizeof frame_, seq_++, params_.sysid, params_.compid,
                                   msgid, payload, len);
    if (n > 0) deliver(to, frame_, n);
}

void Telemetry::deliver(const Route& to, const uint8_t* bytes, size_t len) {
    if (to.udp) {
        if (to.udp->send(bytes, len) == static_cast<ssize_t>(len))
            stats_.udp_sent.fetch_add(1, kRelaxed);
        else
            stats_.udp_dropped.fetch_add(1, kRelaxed);
    }
    if (to.serial) serial_enqueue(bytes, len);
}

void Telemetry::pose(const fusion::PoseSample& p) {
    // MAVLink's ODOMETRY.quality: 1..100, -1 failed. A pose the motion
    // model bridged (a stall) is the worst that is still a pose: 1; a frame
    // no motion was found for: -1. Measured: the inliers' share, at least 1.
    // No frame at all (a camera outage: the last pose turned by the gyro,
    // position held): 0, MAVLink's "unknown".
    const int quality = p.valid_increment
                            ? std::clamp(100 * p.inliers / std::max(1, params_.max_patches), 1, 100)
                        : (p.flags & fusion::kPoseGyroOnly)  ? 0
                        : (p.flags & fusion::kPosePredicted) ? 1
                                                             : -1;
    if (mavlink_.any()) {
        constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
        mavlink::Odometry o;
        o.time_usec = static_cast<uint64_t>(p.t / 1000);
        o.x = static_cast<float>(p.x);
        o.y = static_cast<float>(p.y);
        o.z = static_cast<float>(p.z);
        o.q[0] = static_cast<float>(p.qw);
        o.q[1] = static_cast<float>(p.qx);
        o.q[2] = static_cast<float>(p.qy);
        o.q[3] = static_cast<float>(p.qz);
        // The estimator's world-frame velocity (NaN: unknown, as MAVLink has it).
        o.vx = static_cast<float>(p.vx);
        o.vy = static_cast<float>(p.vy);
        o.vz = std::isnan(p.vx) ? kNaN : 0.0f;  // on the floor
        o.yawspeed = static_cast<float>(p.yaw_rate);
        o.rollspeed = o.pitchspeed = kNaN;
        o.reset_counter = reset_counter_;
        send_odometry(o, quality);
    }
    if (text_.any()) {
        char line[160];
        const size_t n = format_pose_line(p, quality, line, sizeof line);
        deliver(text_, reinterpret_cast<const uint8_t*>(line), n);
    }
    if (p.mapped) map_pose(p, quality);
    stats_.poses.fetch_add(1, kRelaxed);
}

// Covariances unknown (MAVLink: a NaN first element), the quality, out.
void Telemetry::send_odometry(mavlink::Odometry& o, int quality) {
    constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
    o.pose_covariance[0] = kNaN;
    o.velocity_covariance[0] = kNaN;
    o.quality = static_cast<int8_t>(quality);
    uint8_t payload[mavlink::kMaxPayload] = {};
    send_mavlink(mavlink_, mavlink::kMsgOdometry, payload, mavlink::encode_odometry(o, payload));
}

// The floor map's estimate: a second ODOMETRY (estimator_type VISION, its
// own reset_counter: the closures that moved it) and the M line.
void Telemetry::map_pose(const fusion::PoseSample& p, int quality) {
    if (mavlink_.any()) {
        constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
        mavlink::Odometry o;
        o.time_usec = static_cast<uint64_t>(p.t / 1000);
        o.x = static_cast<float>(p.map_x);
        o.y = static_cast<float>(p.map_y);
        o.q[0] = static_cast<float>(std::cos(p.map_yaw / 2));
        o.q[3] = static_cast<float>(std::sin(p.map_yaw / 2));
        o.vx = o.vy = o.vz = o.rollspeed = o.pitchspeed = o.yawspeed = kNaN;
        o.reset_counter = p.map_resets;
        o.estimator_type = mavlink::kEstimatorVision;
        send_odometry(o, quality);
    }
    if (text_.any()) {
        char line[120];
        const size_t n = format_map_line(p, line, sizeof line);
        deliver(text_, reinterpret_cast<const uint8_t*>(line), n);
    }
}

void Telemetry::heartbeat(bool healthy) {
    mavlink::Heartbeat h;
    h.system_status = healthy ? 4 : 5;  // MAV_STATE_ACTIVE / MAV_STATE_CRITICAL
    uint8_t payload[mavlink::kMaxPayload] = {};
    const size_t len = mavlink::encode_heartbeat(h, payload);
    send_mavlink(mavlink_, mavlink::kMsgHeartbeat, payload, len);
    stats_.heartbeats.fetch_add(1, kRelaxed);
}

void Telemetry::status(const char* line, uint8_t severity) {
    const size_t len = std::strlen(line);
    if (mavlink_.any()) {
        ++status_id_;
        if (status_id_ == 0) status_id_ = 1;  // 0 means "not chunked"
        uint8_t payload[mavlink::kMaxPayload] = {};
        for (size_t off = 0, chunk = 0; off < len && chunk < 256;
             off += mavlink::kStatusTextLen, ++chunk) {
            const size_t n = mavlink::encode_statustext(
                severity, line + off, std::min(mavlink::kStatusTextLen, len - off), status_id_,
                static_cast<uint8_t>(chunk), payload);
            send_mavlink(mavlink_, mavlink::kMsgStatusText, payload, n);
        }
    }
    if (text_.any()) {
        char text[1024];
        const int n = std::snprintf(text, sizeof text, "S %s\n", line);
        size_t text_len = n < 0 ? 0 : std::min(static_cast<size_t>(n), sizeof text - 1);
        if (text_len > 0) text[text_len - 1] = '\n';  // a cut line still ends its line
        deliver(text_, reinterpret_cast<const uint8_t*>(text), text_len);
    }
    stats_.statuses.fetch_add(1, kRelaxed);
}

TelemetryStats Telemetry::stats() const {
    TelemetryStats s;
    s.poses = stats_.poses.load(kRelaxed);
    s.heartbeats = stats_.heartbeats.load(kRelaxed);
    s.statuses = stats_.statuses.load(kRelaxed);
    s.udp_sent = stats_.udp_sent.load(kRelaxed);
    s.udp_dropped = stats_.udp_dropped.load(kRelaxed);
    s.serial_bytes = stats_.serial_bytes.load(kRelaxed);
    s.serial_dropped = stats_.serial_dropped.load(kRelaxed);
    return s;
}

}  // namespace suelo
