#include "station/telemetry_reader.h"

#include "base/rotation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>

namespace suelo::station {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;
constexpr hal::TimeNs kPreferMavlink = 2 * hal::kNsPerSec;

}  // namespace

void TelemetryReader::datagram(const uint8_t* data, size_t len, hal::TimeNs now) {
    if (len == 0) return;
    if (data[0] == mavlink::kStx) {
        udp_parser_.datagram(data, len, [&](const mavlink::Frame& f) { frame(f, now); });
        return;
    }
    std::istringstream lines(std::string(reinterpret_cast<const char*>(data), len));
    std::string l;
    while (std::getline(lines, l))
        line(l, now);
}

void TelemetryReader::serial(const uint8_t* data, size_t len, hal::TimeNs now) {
    for (size_t k = 0; k < len; ++k) {
        mavlink::Frame f;
        if (serial_parser_.push(data[k], f)) {
            do
                frame(f, now);
            while (serial_parser_.next(f));
        }
        // Text lines: MAVLink bytes between them only spoil the line they
        // fall into, which then does not parse.
        const char c = static_cast<char>(data[k]);
        if (c == '\n') {
            line(serial_line_, now);
            serial_line_.clear();
        } else if (serial_line_.size() < 2048) {
            serial_line_ += c;
        }
    }
}

void TelemetryReader::frame(const mavlink::Frame& f, hal::TimeNs now) {
    if (f.msgid == mavlink::kMsgHeartbeat) {
        sink_.heartbeat();
    } else if (f.msgid == mavlink::kMsgOdometry) {
        mavlink::Odometry o;
        mavlink::decode_odometry(f.payload, o);
        Pose p;
        p.t = 1e-6 * static_cast<double>(o.time_usec);
        p.x = o.x;
        p.y = o.y;
        p.z = o.z;
        p.qw = o.q[0];
        p.qx = o.q[1];
        p.qy = o.q[2];
        p.qz = o.q[3];
        const Quaternion q{p.qw, p.qx, p.qy, p.qz};
        p.roll = kRadToDeg * roll_of(q);
        p.pitch = kRadToDeg * pitch_of(q);
        p.yaw = kRadToDeg * yaw_of(q);
        p.quality = o.quality;
        emit_pose(p, true, now);
    } else if (f.msgid == mavlink::kMsgStatusText) {
        // The chunks of one line share an id.
        mavlink::StatusText st;
        mavlink::decode_statustext(f.payload, st);
        if (st.id == 0) {
            emit_status(std::string(st.text, st.len));
            return;
        }
        if (st.chunk_seq == 0) chunks_[st.id].clear();
        chunks_[st.id].append(st.text, st.len);
        if (st.len < mavlink::kStatusTextLen) {  // a short chunk ends the line
            emit_status(chunks_[st.id]);
            chunks_.erase(st.id);
        }
        while (chunks_.size() > 8)  // lost ends of lines do not pile up
            chunks_.erase(chunks_.begin());
    }
}

void TelemetryReader::line(const std::string& text, hal::TimeNs now) {
    if (text.rfind("P ", 0) == 0) {
        Pose p;
        if (std::sscanf(text.c_str(), "P %lf %lf %lf %lf %lf %lf %lf %d", &p.t, &p.x, &p.y, &p.z,
                        &p.roll, &p.pitch, &p.yaw, &p.quality) != 8)
            return;
        const Quaternion q =
            quaternion_from_euler(p.roll / kRadToDeg, p.pitch / kRadToDeg, p.yaw / kRadToDeg);
        p.qw = q.w;
        p.qx = q.x;
        p.qy = q.y;
        p.qz = q.z;
        emit_pose(p, false, now);
    } else if (text.rfind("S ", 0) == 0) {
        // With both formats on, the status also comes as STATUSTEXT: take that.
        if (now - last_mavlink_pose_ < kPreferMavlink) return;
        emit_status(text.substr(2));
    }
}

void TelemetryReader::emit_pose(const Pose& p, bool from_mavlink, hal::TimeNs now) {
    // A NaN time would pass the ordering test below and reset it for the next
    // pose (tests/fuzz/found/telemetry_reader/nan-time).
    if (!std::isfinite(p.t)) {
        ++invalid_;
        return;
    }
    if (from_mavlink) {
        last_mavlink_pose_ = now;
    } else if (now - last_mavlink_pose_ < kPreferMavlink) {
        ++duplicates_;  // the same pose came as ODOMETRY
        return;
    }
    if (p.t <= last_t_) {  // duplicate or out of order
        ++duplicates_;
        return;
    }
    last_t_ = p.t;
    ++poses_;
    sink_.pose(p);
}

void TelemetryReader::emit_status(const std::string& text) {
    if (text == last_status_) return;
    last_status_ = text;
    sink_.status(text);
}

}  // namespace suelo::station
