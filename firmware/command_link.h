// Drive commands from the station: MAVLink 2 MANUAL_CONTROL (#69) in UDP
// datagrams, accepted only when signed with the robot's key, addressed to
// its system id, and newer than the last one (signature timestamp).
//   x: -1000..1000 -> v = x / 1000 * max_speed        (forward positive)
//   r: -1000..1000 -> omega = -r / 1000 * max_turn_rate (r positive turns
//                     clockwise, as MAVLink's yaw axis does)
// Everything else is dropped and counted by kind. Without a key no command
// is ever accepted (every frame counts as unsigned).
#pragma once

#include <atomic>
#include <cstdint>

#include "drivers/differential_drive.h"
#include "firmware/mavlink.h"
#include "hal/datagram.h"

namespace suelo {

struct CommandStats {
    uint64_t datagrams = 0;
    uint64_t empty = 0;  // 0-byte datagrams (in `datagrams`, not a rejection)
    uint64_t accepted = 0;
    uint64_t unsigned_rejected = 0;
    uint64_t bad_signature = 0;
    uint64_t replayed = 0;
    uint64_t malformed = 0;     // bad CRC, length, flags, truncated, junk bytes
    uint64_t wrong_target = 0;  // MANUAL_CONTROL for another system
    uint64_t ignored = 0;       // valid signed frames of other messages
    uint64_t rejected() const {
        return unsigned_rejected + bad_signature + replayed + malformed + wrong_target;
    }
};

class CommandLink {
  public:
    // key may be null (commands disabled). Limits scale the axes.
    CommandLink(hal::Datagram& link, const mavlink::SigningKey* key, uint8_t sysid,
                double max_speed_mps, double max_turn_rate_rps);
    // Reads every waiting datagram. Returns true with `out` set to the newest
    // accepted command when at least one arrived.
    bool poll(drivers::DriveCommand& out);
    // See mavlink::Parser::set_min_timestamp.
    void set_min_timestamp(uint64_t ts) { parser_.set_min_timestamp(ts); }
    CommandStats stats() const;  // any thread
    bool enabled() const { return key_ != nullptr; }

  private:
    void publish();

    hal::Datagram& link_;
    const mavlink::SigningKey* key_;
    uint8_t sysid_;
    double max_speed_, max_turn_rate_;
    mavlink::Parser parser_;
    uint64_t datagrams_ = 0, empty_ = 0, accepted_ = 0, wrong_target_ = 0, ignored_ = 0,
             truncated_ = 0;
    uint64_t disabled_ = 0;  // frames seen while no key is configured
    struct Published {
        std::atomic<uint64_t> datagrams{0}, empty{0}, accepted{0}, unsigned_rejected{0},
            bad_signature{0}, replayed{0}, malformed{0}, wrong_target{0}, ignored{0};
    } pub_;
};

}  // namespace suelo
