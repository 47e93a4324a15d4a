#include "firmware/link/command_link.h"

#include <algorithm>
#include <cerrno>

namespace suelo {

CommandLink::CommandLink(hal::Datagram& link, const mavlink::SigningKey* key, uint8_t sysid,
                         double max_speed_mps, double max_turn_rate_rps, const hal::Clock& utc)
    : link_(link),
      key_(key),
      sysid_(sysid),
      max_speed_(max_speed_mps),
      max_turn_rate_(max_turn_rate_rps),
      utc_(utc),
      parser_(key) {
    parser_.set_prefilter(&CommandLink::prefilter, this);
    const uint64_t now = utc_timestamp();
    parser_.set_min_timestamp(now > CommandPolicy::kMaxAge ? now - CommandPolicy::kMaxAge : 0);
}

uint64_t CommandLink::utc_timestamp() const {
    const hal::TimeNs t = utc_.now();
    return mavlink::signing_timestamp(t > 0 ? static_cast<uint64_t>(t / hal::kNsPerUs) : 0);
}

bool CommandLink::prefilter(void* self, uint32_t msgid, const uint8_t* payload, uint8_t len) {
    CommandLink& l = *static_cast<CommandLink*>(self);
    if (!l.key_) return true;  // counted as disabled below, whatever it is
    if (msgid != mavlink::kMsgManualControl) {
        ++l.ignored_;
        return false;
    }
    const uint8_t target = len > 10 ? payload[10] : 0;  // MAVLink 2 drops trailing zeros
    if (target != l.sysid_) {
        ++l.wrong_target_;
        return false;
    }
    return true;
}

bool CommandLink::take(drivers::DriveCommand& out) {
    return accepted_commands_.pop_latest(out);
}

int CommandLink::receive(hal::TimeNs now) {
    parser_.set_max_timestamp(utc_timestamp() + CommandPolicy::kMaxAhead);
    uint8_t buf[2048];
    int i = 0;
    for (; i < CommandPolicy::kMaxDatagramsPerPoll; ++i) {
        const ssize_t n = link_.receive(buf, sizeof buf, nullptr);
        if (n < 0) {  // -EAGAIN: nothing waiting
            if (n != -EAGAIN) ++socket_errors_;
            break;
        }
        ++datagrams_;
        if (n == 0) {  // UDP allows empty datagrams; they carry nothing
            ++empty_;
            continue;
        }
        const uint64_t checked = parser_.stats().checked;
        parser_.datagram(buf, static_cast<size_t>(n), [&](const mavlink::Frame& f) {
            if (!key_) {  // no key: nothing is ever accepted
                ++disabled_;
                return;
            }
            mavlink::ManualControl mc;  // the prefilter let only this system's #69 through
            mavlink::decode_manual_control(f.payload, sizeof f.payload, mc);
            const double x = std::clamp(mc.x / 1000.0, -1.0, 1.0);
            const double r = std::clamp(mc.r / 1000.0, -1.0, 1.0);
            drivers::DriveCommand cmd;
            cmd.v = x * max_speed_;
            cmd.omega = -r * max_turn_rate_;
            ++accepted_;
            accepted_commands_.push(cmd);  // full (64 unread): dropped, counted by the ring
        });
        if (parser_.stats().checked == checked) {
            ++junk_;
            junk_bytes_ += static_cast<uint64_t>(n);
        }
    }
    update_rate(now, static_cast<uint64_t>(i), i == CommandPolicy::kMaxDatagramsPerPoll);
    publish();
    return i;
}

void CommandLink::update_rate(hal::TimeNs now, uint64_t datagrams, bool capped) {
    if (capped) ++capped_;
    if (window_start_ == INT64_MIN)  // the first poll's datagrams arrived before any window
        window_start_ = now;
    else
        window_datagrams_ += datagrams;
    if (now - window_start_ >= hal::kNsPerSec) {
        rate_ = window_datagrams_ * static_cast<uint64_t>(hal::kNsPerSec) /
                static_cast<uint64_t>(now - window_start_);
        window_start_ = now;
        window_datagrams_ = 0;
    }
    flood_ = capped || rate_ > CommandPolicy::kFloodRate;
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
    pub_.future.store(s.future, r);
    pub_.malformed.store(s.bad_crc + s.bad_length + s.bad_flags + s.unknown_message + s.truncated,
                         r);
    pub_.junk.store(junk_, r);
    pub_.socket_errors.store(socket_errors_, r);
    pub_.junk_bytes.store(junk_bytes_, r);
    pub_.wrong_target.store(wrong_target_, r);
    pub_.ignored.store(ignored_, r);
    pub_.hashed.store(s.hashed, r);
    pub_.capped.store(capped_, r);
    pub_.rate.store(rate_, r);
    pub_.flood.store(flood_, r);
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
    s.future = pub_.future.load(r);
    s.malformed = pub_.malformed.load(r);
    s.junk = pub_.junk.load(r);
    s.socket_errors = pub_.socket_errors.load(r);
    s.junk_bytes = pub_.junk_bytes.load(r);
    s.wrong_target = pub_.wrong_target.load(r);
    s.ignored = pub_.ignored.load(r);
    s.hashed = pub_.hashed.load(r);
    s.capped_polls = pub_.capped.load(r);
    s.rate = pub_.rate.load(r);
    s.flood = pub_.flood.load(r);
    return s;
}

}  // namespace suelo
