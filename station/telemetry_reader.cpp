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
    auto f32 = [&](int off) {
        float v;
        std::memcpy(&v, f.payload + off, 4);
        return static_cast<double>(v);
    };
    if (f.msgid == 0) {
        sink_.heartbeat();
    } else if (f.msgid == 331) {  // ODOMETRY
        uint64_t us = 0;
        for (int i = 0; i < 8; ++i)
            us |= static_cast<uint64_t>(f.payload[i]) << (8 * i);
        Pose p;
        p.t = 1e-6 * static_cast<double>(us);
        p.x = f32(8);
        p.y = f32(12);
        p.z = f32(16);
        p.qw = f32(20);
        p.qx = f32(24);
        p.qy = f32(28);
        p.qz = f32(32);
        const Quaternion q{p.qw, p.qx, p.qy, p.qz};
        p.roll = kRadToDeg * roll_of(q);
        p.pitch = kRadToDeg * pitch_of(q);
        p.yaw = kRadToDeg * yaw_of(q);
        p.quality = static_cast<int8_t>(f.payload[232]);
        emit_pose(p, true, now);
    } else if (f.msgid == 253) {  // STATUSTEXT: the chunks of one line share an id
        const char* text = reinterpret_cast<const char*>(f.payload + 1);
        const size_t n = strnlen(text, mavlink::kStatusTextLen);
        const uint16_t id = static_cast<uint16_t>(f.payload[51] | (f.payload[52] << 8));
        if (id == 0) {
            emit_status(std::string(text, n));
            return;
        }
        if (f.payload[53] == 0) chunks_[id].clear();
        chunks_[id].append(text, n);
        if (n < mavlink::kStatusTextLen) {  // a short chunk ends the line
            emit_status(chunks_[id]);
            chunks_.erase(id);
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
        const Quaternion q = quaternion_from_euler(p.roll / kRadToDeg, p.pitch / kRadToDeg,
                                                   p.yaw / kRadToDeg);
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
