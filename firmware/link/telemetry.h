// The robot's outgoing stream, on UDP and/or serial, each in MAVLink 2, in
// plain text lines, or both:
//   MAVLink: HEARTBEAT (1 Hz), ODOMETRY #331 per pose (frame LOCAL_FLU:
//            the start pose, x forward, z up; quality 0-100 from the share of
//            patches that agreed; reset_counter; estimator_type VIO), and with
//            a floor map a second ODOMETRY of the map-corrected pose
//            (estimator_type VISION; no velocities; its reset_counter counts
//            the loop closures that moved it), STATUSTEXT with the status
//            line in 50-character chunks (one id, chunk_seq counting up).
//   text:    one line per pose and per status, so `nc -ul 14550` or a
//            serial terminal shows them:
//     P <t_s> <x_m> <y_m> <z_m> <roll_deg> <pitch_deg> <yaw_deg> <quality>
//     M <t_s> <x_m> <y_m> <yaw_deg> <resets>      (with a floor map: its pose)
//     S t=<t_s> key=value ...
// Nothing blocks: a datagram the socket refuses and a message that does not
// fit the serial buffer are dropped whole and counted.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <string>

#include "fusion/planar_pose.h"
#include "hal/byte_stream.h"
#include "hal/datagram.h"
#include "protocol/mavlink.h"

namespace suelo {

enum class StreamFormat : uint8_t { kMavlink, kText, kBoth };
bool parse_stream_format(const std::string& text, StreamFormat& out);

struct TelemetryParams {
    StreamFormat udp_format = StreamFormat::kBoth;
    StreamFormat serial_format = StreamFormat::kText;
    uint8_t sysid = 1;
    uint8_t compid = mavlink::kCompVisualInertialOdometry;
    int max_patches = 64;  // quality = 100 * agreeing patches / max_patches
};

struct TelemetryStats {
    uint64_t poses = 0, heartbeats = 0, statuses = 0;
    uint64_t udp_sent = 0, udp_dropped = 0;         // datagrams
    uint64_t serial_bytes = 0, serial_dropped = 0;  // bytes written / messages dropped
};

// The text line of a pose (no allocation). Returns its length.
size_t format_pose_line(const fusion::PoseSample& p, int quality, char* out, size_t cap);
// The M line of a pose's map estimate.
size_t format_map_line(const fusion::PoseSample& p, char* out, size_t cap);

class Telemetry {
  public:
    // Either output may be null (not configured).
    Telemetry(const TelemetryParams& params, hal::Datagram* udp, hal::ByteStream* serial);

    void pose(const fusion::PoseSample& p);
    void heartbeat(bool healthy);
    // One status line ("key=value ..." without the "S " prefix).
    void status(const char* line, uint8_t severity);
    // Moves buffered serial bytes to the port; call every cycle.
    void flush();
    // A new estimate origin (the reset_counter of ODOMETRY counts them).
    void reset() { ++reset_counter_; }
    TelemetryStats stats() const;

  private:
    // Where one format goes: the UDP link and/or the serial port.
    struct Route {
        hal::Datagram* udp = nullptr;
        bool serial = false;
        bool any() const { return udp || serial; }
    };
    Route route(StreamFormat want) const;
    void map_pose(const fusion::PoseSample& p, int quality);
    void send_odometry(mavlink::Odometry& o, int quality);
    void send_mavlink(const Route& to, uint32_t msgid, const uint8_t* payload, size_t len);
    // One message to the UDP link and/or the serial buffer.
    void deliver(const Route& to, const uint8_t* bytes, size_t len);
    void serial_enqueue(const uint8_t* data, size_t len);

    TelemetryParams params_;
    hal::Datagram* udp_;
    hal::ByteStream* serial_;
    Route mavlink_, text_;  // fixed by the formats
    uint8_t seq_ = 0;
    uint8_t reset_counter_ = 0;
    uint16_t status_id_ = 0;
    uint8_t frame_[mavlink::kMaxFrame];
    static constexpr size_t kSerialBuffer = 8192;
    uint8_t serial_buf_[kSerialBuffer];
    size_t serial_head_ = 0, serial_len_ = 0;  // FIFO
    struct Counters {
        std::atomic<uint64_t> poses{0}, heartbeats{0}, statuses{0}, udp_sent{0}, udp_dropped{0},
            serial_bytes{0}, serial_dropped{0};
    } stats_;
};

}  // namespace suelo
