// MAVLink 2 framing, written here (no Debian library has it): packing with
// CRC-16/MCRF4XX and CRC_EXTRA, optional signing (SHA-256 from Nettle:
// 6-byte signature over key, header, payload, CRC, link id and 48-bit
// timestamp), the messages suelo sends (HEARTBEAT #0, ODOMETRY #331,
// STATUSTEXT #253), reads (MANUAL_CONTROL #69), and a byte-stream parser that checks length,
// CRC, signature and timestamp order and counts every kind of rejection.
// No allocation; all buffers are fixed.
#pragma once

#include <cstddef>
#include <cstdint>

namespace suelo::mavlink {

constexpr uint8_t kStx = 0xfd;
constexpr size_t kHeaderLen = 10;
constexpr size_t kSignatureLen = 13;
constexpr size_t kMaxPayload = 255;
constexpr size_t kMaxFrame = kHeaderLen + kMaxPayload + 2 + kSignatureLen;
constexpr uint8_t kIncompatSigned = 0x01;

// The messages suelo knows, by id, and the component ids it uses.
constexpr uint32_t kMsgHeartbeat = 0;
constexpr uint32_t kMsgManualControl = 69;
constexpr uint32_t kMsgStatusText = 253;
constexpr uint32_t kMsgOdometry = 331;
constexpr uint8_t kCompVisualInertialOdometry = 197;  // MAV_COMP_ID_VISUAL_INERTIAL_ODOMETRY
constexpr uint8_t kCompMissionPlanner = 190;          // the station's drive commands
constexpr uint8_t kSysGroundStation = 255;

uint16_t crc_accumulate(uint8_t byte, uint16_t crc);
uint16_t crc_x25(const uint8_t* data, size_t len, uint16_t crc = 0xffff);

struct MessageInfo {
    uint32_t id;
    uint8_t crc_extra;
    uint8_t min_len;
    uint8_t max_len;
};
const MessageInfo* find_message(uint32_t id);

struct SigningKey {
    uint8_t secret[32];
};

// 10 us units since 2015-01-01 00:00 UTC, from Unix time in microseconds.
uint64_t signing_timestamp(uint64_t unix_us);

// Packs one frame. Trailing zero bytes of the payload are dropped, as
// MAVLink 2 requires. With `key`, the frame is signed. Returns the frame
// length, or 0 when it does not fit or the message is unknown.
size_t pack(uint8_t* out, size_t cap, uint8_t seq, uint8_t sysid, uint8_t compid, uint32_t msgid,
            const uint8_t* payload, size_t len, const SigningKey* key = nullptr,
            uint8_t link_id = 0, uint64_t timestamp = 0);

struct Heartbeat {
    uint32_t custom_mode = 0;
    uint8_t type = 10;      // MAV_TYPE_GROUND_ROVER
    uint8_t autopilot = 8;  // MAV_AUTOPILOT_INVALID: not a flight controller
    uint8_t base_mode = 0;
    uint8_t system_status = 4;  // MAV_STATE_ACTIVE
    uint8_t mavlink_version = 3;
};
size_t encode_heartbeat(const Heartbeat& h, uint8_t* payload);  // returns 9

constexpr uint8_t kEstimatorVio = 3;     // MAV_ESTIMATOR_TYPE_VIO: the odometry
constexpr uint8_t kEstimatorVision = 2;  // MAV_ESTIMATOR_TYPE_VISION: the floor map's pose

struct Odometry {
    uint64_t time_usec = 0;
    float x = 0, y = 0, z = 0;
    float q[4] = {1, 0, 0, 0};  // w, x, y, z
    float vx = 0, vy = 0, vz = 0;
    float rollspeed = 0, pitchspeed = 0, yawspeed = 0;
    float pose_covariance[21] = {};
    float velocity_covariance[21] = {};
    uint8_t frame_id = 21;        // MAV_FRAME_LOCAL_FLU: the start pose, x forward, z up
    uint8_t child_frame_id = 21;  // velocities given in the same frame
    uint8_t reset_counter = 0;
    uint8_t estimator_type = kEstimatorVio;
    int8_t quality = -1;  // 0..100, -1 unknown
};
size_t encode_odometry(const Odometry& o, uint8_t* payload);  // returns 233
// Payload (zero-extended to its full length, 233) -> message.
void decode_odometry(const uint8_t* payload, Odometry& out);

// STATUSTEXT: up to 50 characters per message; longer texts go out in
// chunks that share `id` and count up in chunk_seq (MAVLink 2 extension).
constexpr size_t kStatusTextLen = 50;
constexpr uint8_t kSeverityInfo = 6, kSeverityWarning = 4, kSeverityError = 3;
size_t encode_statustext(uint8_t severity, const char* text, size_t len, uint16_t id,
                         uint8_t chunk_seq, uint8_t* payload);  // returns 54
struct StatusText {
    uint8_t severity = 0;
    char text[kStatusTextLen + 1] = {};  // NUL-terminated
    size_t len = 0;                      // < kStatusTextLen: the last chunk of a text
    uint16_t id = 0;                     // 0: a text of one chunk
    uint8_t chunk_seq = 0;
};
// Payload (zero-extended to its full length, 54) -> message.
void decode_statustext(const uint8_t* payload, StatusText& out);

struct ManualControl {
    int16_t x = 0, y = 0, z = 0, r = 0;
    uint16_t buttons = 0;
    uint8_t target = 0;
};
// Payload (zero-extended to its full length) -> message.
bool decode_manual_control(const uint8_t* payload, size_t len, ManualControl& out);

struct Frame {
    uint8_t seq = 0, sysid = 0, compid = 0;
    uint32_t msgid = 0;
    uint8_t len = 0;
    bool signed_frame = false;
    uint8_t link_id = 0;
    uint64_t timestamp = 0;
    uint8_t payload[kMaxPayload] = {};  // zero-extended to the message's max length
};

struct ParserStats {
    uint64_t frames = 0;
    uint64_t bad_crc = 0;
    uint64_t unknown_message = 0;
    uint64_t bad_length = 0;
    uint64_t bad_flags = 0;
    uint64_t unsigned_rejected = 0;
    uint64_t bad_signature = 0;
    uint64_t replayed = 0;   // timestamp not newer than the last one on that link
    uint64_t future = 0;     // timestamp later than set_max_timestamp() allows
    uint64_t checked = 0;    // frames whose length and CRC checked out (accepted or not)
    uint64_t filtered = 0;   // refused by the prefilter, before any signature was computed
    uint64_t hashed = 0;     // signatures computed (SHA-256: the costly step)
    uint64_t resyncs = 0;    // bytes skipped looking for a frame start
    uint64_t truncated = 0;  // frames cut off by end_of_packet()
};

// Asked about every frame whose length and CRC checked out, before its
// signature is computed: false drops it (counted as `filtered`). payload is
// the frame's `len` bytes as sent (MAVLink 2 drops trailing zeros).
using Prefilter = bool (*)(void* ctx, uint32_t msgid, const uint8_t* payload, uint8_t len);

class Parser {
  public:
    // With a key, only frames signed with it are accepted.
    explicit Parser(const SigningKey* key = nullptr) : key_(key) {}
    // Feeds one byte. Returns true when `out` holds a complete, accepted frame.
    // A rejected frame gives back every byte after its start marker, so a
    // good frame hidden behind garbage or a truncated frame is still found.
    bool push(uint8_t byte, Frame& out);
    // Another frame already complete in the buffer (call until false after
    // a batch of bytes, e.g. the end of a datagram).
    bool next(Frame& out) { return process(out); }
    // The end of a datagram: a MAVLink frame never spans two, so an
    // incomplete frame left in the buffer is truncated (counted) and dropped,
    // and the bytes after its start marker are searched for frames again.
    // Call after next() returned false, and again while it returns true.
    bool end_of_packet(Frame& out);
    // A whole datagram: every accepted frame in it goes to on_frame(const
    // Frame&), a frame cut by its end is dropped (and counted).
    template <typename OnFrame>
    void datagram(const uint8_t* data, size_t len, OnFrame&& on_frame) {
        Frame f;
        for (size_t k = 0; k < len; ++k)
            if (push(data[k], f)) do
                    on_frame(f);
                while (next(f));
        while (end_of_packet(f))
            on_frame(f);
    }
    const ParserStats& stats() const { return stats_; }
    // Signed frames must be newer than this on every link (MAVLink's rule for
    // a new stream: not more than a minute older than the local clock), so a
    // recording of old commands cannot be replayed after a restart.
    void set_min_timestamp(uint64_t ts) {
        for (auto& t : last_timestamp_)
            if (t < ts) t = ts;
    }
    // Signed frames stamped later than this are refused (counted as
    // `future`): one frame stamped far ahead would otherwise make every
    // later one look replayed.
    void set_max_timestamp(uint64_t ts) { max_timestamp_ = ts; }
    void set_prefilter(Prefilter f, void* ctx) {
        prefilter_ = f;
        prefilter_ctx_ = ctx;
    }

  private:
    bool process(Frame& out);
    bool finish(Frame& out);
    // The timestamp window and the signature of the frame in buf_.
    bool check_signature(uint8_t len, bool is_signed, uint8_t& link, uint64_t& ts);
    void consume(size_t n);

    const SigningKey* key_;
    uint8_t buf_[kMaxFrame];
    size_t have_ = 0;
    uint64_t last_timestamp_[256] = {};  // per link id
    uint64_t max_timestamp_ = UINT64_MAX;
    Prefilter prefilter_ = nullptr;
    void* prefilter_ctx_ = nullptr;
    ParserStats stats_;
};

}  // namespace suelo::mavlink
