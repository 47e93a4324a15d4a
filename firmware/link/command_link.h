// Drive commands from the station: MAVLink 2 MANUAL_CONTROL (#69) in UDP
// datagrams, accepted only when signed with the robot's key, addressed to
// its system id, and stamped inside the window of CommandPolicy.
//   x: -1000..1000 -> v = x / 1000 * max_speed        (forward positive)
//   r: -1000..1000 -> omega = -r / 1000 * max_turn_rate (r positive turns
//                     clockwise, as MAVLink's yaw axis does)
// Everything else is dropped and counted by kind. Without a key no command
// is ever accepted (every frame counts as unsigned).
#pragma once

#include <atomic>
#include <cstdint>

#include "base/ring.h"
#include "drivers/differential_drive.h"
#include "hal/clock.h"
#include "hal/datagram.h"
#include "protocol/mavlink.h"

namespace suelo {

// The one command-link policy, for suelo run and suelo sim alike.
struct CommandPolicy {
    // Signing timestamps are 10 us units since 2015 (MAVLink). A link's first
    // frame may be at most a minute older than the robot's clock at start
    // (the MAVLink signing rule for a new stream), and no frame may be more
    // than a minute ahead of it: one frame stamped far in the future would
    // make every later command look replayed until a restart. The robot's
    // UTC clock must therefore be set (NTP or RTC) within a minute.
    static constexpr uint64_t kMaxAge = 60 * 100000;
    static constexpr uint64_t kMaxAhead = 60 * 100000;
    // Each poll reads until the socket is empty (-EAGAIN), at most this many
    // datagrams: more than a receive queue holds (the default 208 KiB
    // rmem holds about 300 small datagrams, 4096 fill 3-5 MiB), so a flood
    // is drained every tick and a valid command queued behind it is read in
    // the same tick. Junk costs a recvfrom and a scan for 0xfd (about a
    // microsecond), so the cap keeps a poll well inside the 20 ms link period.
    static constexpr int kMaxDatagramsPerPoll = 4096;
    // Datagrams per second above which the status says flood=yes (the
    // station sends 10 commands a second).
    static constexpr uint64_t kFloodRate = 500;
};

struct CommandStats {
    uint64_t datagrams = 0;
    uint64_t empty = 0;  // 0-byte datagrams (in `datagrams`, not a rejection)
    uint64_t accepted = 0;
    uint64_t unsigned_rejected = 0;
    uint64_t bad_signature = 0;
    uint64_t replayed = 0;       // not newer than the last on its link, or too old at start
    uint64_t future = 0;         // stamped more than kMaxAhead ahead of the robot's clock
    uint64_t malformed = 0;      // bad CRC, length, flags, truncated
    uint64_t junk = 0;           // non-empty datagrams without any frame that passed its CRC
    uint64_t junk_bytes = 0;     // the bytes of those datagrams
    uint64_t socket_errors = 0;  // receive() failures other than -EAGAIN
    uint64_t wrong_target = 0;   // MANUAL_CONTROL for another system
    uint64_t ignored = 0;        // frames of other messages (not checked further)
    uint64_t hashed = 0;         // signatures computed
    uint64_t capped_polls = 0;   // polls that stopped at kMaxDatagramsPerPoll
    uint64_t rate = 0;           // datagrams per second over the last second
    bool flood = false;          // rate > kFloodRate, or the last poll was capped
    // Frames refused (junk datagrams hold no frame, so they are not in it).
    uint64_t rejected() const {
        return unsigned_rejected + bad_signature + replayed + future + malformed + wrong_target;
    }
};

class CommandLink {
  public:
    // key may be null (commands disabled). Limits scale the axes. utc is the
    // robot's clock in ns since 1970-01-01 UTC (CLOCK_REALTIME on the robot)
    // for the timestamp window.
    CommandLink(hal::Datagram& link, const mavlink::SigningKey* key, uint8_t sysid,
                double max_speed_mps, double max_turn_rate_rps, const hal::Clock& utc);
    // Reads every waiting datagram (up to the policy's cap) and queues the
    // accepted commands. now: monotonic time (for the rate). Returns the
    // number of datagrams read. One thread: the receiver (Robot's "cmdrx"
    // event loop, which reads as datagrams arrive, so a flood cannot fill
    // the socket's queue between link ticks and push commands out of it).
    int receive(hal::TimeNs now);
    // The newest command queued by receive() since the last take(): true
    // with `out` set. One thread: the link loop. No allocation, no waiting.
    bool take(drivers::DriveCommand& out);
    // Both, on one thread: receive(now), then take(out).
    bool poll(hal::TimeNs now, drivers::DriveCommand& out) {
        receive(now);
        return take(out);
    }
    // See mavlink::Parser::set_min_timestamp.
    void set_min_timestamp(uint64_t ts) { parser_.set_min_timestamp(ts); }
    CommandStats stats() const;  // any thread
    bool enabled() const { return key_ != nullptr; }

  private:
    // Before the signature: only MANUAL_CONTROL for this system is hashed.
    static bool prefilter(void* self, uint32_t msgid, const uint8_t* payload, uint8_t len);
    uint64_t utc_timestamp() const;  // the robot's clock as a signing timestamp
    void update_rate(hal::TimeNs now, uint64_t datagrams, bool capped);
    void publish();

    hal::Datagram& link_;
    const mavlink::SigningKey* key_;
    uint8_t sysid_;
    double max_speed_, max_turn_rate_;
    const hal::Clock& utc_;
    mavlink::Parser parser_;
    SpscRing<drivers::DriveCommand, 64> accepted_commands_;  // receive() -> take()
    uint64_t datagrams_ = 0, empty_ = 0, junk_ = 0, junk_bytes_ = 0, socket_errors_ = 0,
             accepted_ = 0, wrong_target_ = 0, ignored_ = 0, capped_ = 0;
    uint64_t disabled_ = 0;  // frames seen while no key is configured
    hal::TimeNs window_start_ = INT64_MIN;
    uint64_t window_datagrams_ = 0, rate_ = 0;
    bool flood_ = false;
    struct Published {
        std::atomic<uint64_t> datagrams{0}, empty{0}, accepted{0}, unsigned_rejected{0},
            bad_signature{0}, replayed{0}, future{0}, malformed{0}, junk{0}, junk_bytes{0},
            socket_errors{0}, wrong_target{0}, ignored{0}, hashed{0}, capped{0}, rate{0};
        std::atomic<bool> flood{false};
    } pub_;
};

}  // namespace suelo
