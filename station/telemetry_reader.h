// What the station makes of the robot's stream (firmware/telemetry.h):
// MAVLink 2 ODOMETRY, HEARTBEAT and STATUSTEXT (chunks joined by id), and
// the text lines "P ..." and "S ...", from UDP datagrams or a serial byte
// stream. With both formats on, each pose and status arrives twice: the
// MAVLink copy is kept (for 2 s after the last ODOMETRY, text poses are
// ignored), poses that do not move forward in time are dropped, and a status
// equal to the previous one is not repeated. Pure: no I/O, no clock of its
// own (the caller passes the time).
#pragma once

#include <cstdint>
#include <map>
#include <string>

#include "hal/clock.h"
#include "protocol/mavlink.h"

namespace suelo::station {

struct Pose {
    double t = 0;                         // s, the robot's clock
    double x = 0, y = 0, z = 0;           // m
    double roll = 0, pitch = 0, yaw = 0;  // deg
    double qx = 0, qy = 0, qz = 0, qw = 1;
    int quality = -1;
};

class TelemetryReader {
  public:
    class Sink {
      public:
        virtual ~Sink() = default;
        virtual void pose(const Pose& p) = 0;
        virtual void status(const std::string& line) = 0;  // "key=value ..."
        virtual void heartbeat() {}
    };
    explicit TelemetryReader(Sink& sink) : sink_(sink) {}

    // One UDP datagram (a MAVLink frame or text lines).
    void datagram(const uint8_t* data, size_t len, hal::TimeNs now);
    // Bytes from a serial port, in any chunks.
    void serial(const uint8_t* data, size_t len, hal::TimeNs now);

    uint64_t poses() const { return poses_; }
    uint64_t duplicates() const { return duplicates_; }
    uint64_t invalid() const { return invalid_; }  // poses with a non-finite time or value
    const mavlink::ParserStats& mavlink_stats() const { return udp_parser_.stats(); }

  private:
    void frame(const mavlink::Frame& f, hal::TimeNs now);
    void line(const std::string& text, hal::TimeNs now);
    void emit_pose(const Pose& p, bool from_mavlink, hal::TimeNs now);
    void emit_status(const std::string& text);

    Sink& sink_;
    mavlink::Parser udp_parser_;  // the robot's stream is not signed
    mavlink::Parser serial_parser_;
    std::string serial_line_;
    std::map<uint16_t, std::string> chunks_;  // STATUSTEXT id -> text so far
    std::string last_status_;
    hal::TimeNs last_mavlink_pose_ = INT64_MIN / 2;
    double last_t_ = -1e300;
    uint64_t poses_ = 0, duplicates_ = 0, invalid_ = 0;
};

}  // namespace suelo::station
