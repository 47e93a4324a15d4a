#include "firmware/command_link.h"

#include <algorithm>

namespace suelo {

CommandLink::CommandLink(hal::Datagram& link, const mavlink::SigningKey* key, uint8_t sysid,
                         double max_speed_mps, double max_turn_rate_rps)
    : link_(link),
      key_(key),
      sysid_(sysid),
      max_speed_(max_speed_mps),
      max_turn_rate_(max_turn_rate_rps),
      parser_(key) {}

bool CommandLink::poll(drivers::DriveCommand& out) {
    bool got = false;
    uint8_t buf[2048];
    for (int i = 0; i < 64; ++i) {  // bounded: a flood cannot starve the loop
        const ssize_t n = link_.receive(buf, sizeof buf, nullptr);
        if (n < 0) break;  // -EAGAIN: nothing waiting (or a socket error)
        ++datagrams_;
        if (n == 0) {  // UDP allows empty datagrams; they carry nothing
            ++empty_;
            continue;
        }
        parser_.datagram(buf, static_cast<size_t>(n), [&](const mavlink::Frame& f) {
            if (!key_) {  // no key: nothing is ever accepted
                ++disabled_;
                return;
            }
            if (f.msgid != 69) {
                ++ignored_;
                return;
            }
            mavlink::ManualControl mc;
            if (!mavlink::decode_manual_control(f.payload, f.len, mc)) {
                ++truncated_;
                return;
            }
            if (mc.target != sysid_) {
                ++wrong_target_;
                return;
            }
            const double x = std::clamp(mc.x / 1000.0, -1.0, 1.0);
            const double r = std::clamp(mc.r / 1000.0, -1.0, 1.0);
            out.v = x * max_speed_;
            out.omega = -r * max_turn_rate_;
            ++accepted_;
            got = true;
        });
    }
    publish();
    return got;
}

void CommandLink::publish() {
    const mavlink::ParserStats& s = parser_.stats();
    constexpr auto r = std::memory_order_relaxed;
    pub_.datagrams.store(datagrams_, r);
    pub_.empty.store(empty_, r);
    pub_.accepted.store(accepted_, r);
    pub_.unsigned_rejected.store(s.unsigned_rejected + disabled_, r);
    pub_.bad_signature.store(s.bad_signature, r);
    pub_.replayed.store(s.replayed, r);
    pub_.malformed.store(
        s.bad_crc + s.bad_length + s.bad_flags + s.unknown_message + s.truncated + truncated_, r);
    pub_.wrong_target.store(wrong_target_, r);
    pub_.ignored.store(ignored_, r);
}

CommandStats CommandLink::stats() const {
    constexpr auto r = std::memory_order_relaxed;
    CommandStats s;
    s.datagrams = pub_.datagrams.load(r);
    s.empty = pub_.empty.load(r);
    s.accepted = pub_.accepted.load(r);
    s.unsigned_rejected = pub_.unsigned_rejected.load(r);
    s.bad_signature = pub_.bad_signature.load(r);
    s.replayed = pub_.replayed.load(r);
    s.malformed = pub_.malformed.load(r);
    s.wrong_target = pub_.wrong_target.load(r);
    s.ignored = pub_.ignored.load(r);
    return s;
}

}  // namespace suelo
