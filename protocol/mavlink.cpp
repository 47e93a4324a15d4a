#include "protocol/mavlink.h"

#include <nettle/sha2.h>

#include <cstring>
#include <initializer_list>

namespace suelo::mavlink {
namespace {

const MessageInfo kMessages[] = {
    {0, 50, 9, 9},        // HEARTBEAT
    {69, 243, 11, 30},    // MANUAL_CONTROL
    {253, 83, 51, 54},    // STATUSTEXT
    {331, 91, 230, 233},  // ODOMETRY
};

void put_u16(uint8_t* p, uint16_t v) {
    p[0] = static_cast<uint8_t>(v);
    p[1] = static_cast<uint8_t>(v >> 8);
}
void put_u32(uint8_t* p, uint32_t v) {
    for (int i = 0; i < 4; ++i)
        p[i] = static_cast<uint8_t>(v >> (8 * i));
}
void put_u64(uint8_t* p, uint64_t v) {
    for (int i = 0; i < 8; ++i)
        p[i] = static_cast<uint8_t>(v >> (8 * i));
}
void put_f32(uint8_t* p, float f) {
    uint32_t v;
    std::memcpy(&v, &f, 4);
    put_u32(p, v);
}
int16_t get_i16(const uint8_t* p) {
    return static_cast<int16_t>(p[0] | (p[1] << 8));
}
uint16_t get_u16(const uint8_t* p) {
    return static_cast<uint16_t>(p[0] | (p[1] << 8));
}
uint64_t get_u64(const uint8_t* p) {
    uint64_t v = 0;
    for (int i = 0; i < 8; ++i)
        v |= static_cast<uint64_t>(p[i]) << (8 * i);
    return v;
}
float get_f32(const uint8_t* p) {
    float f;
    std::memcpy(&f, p, 4);
    return f;
}

// SHA-256(secret, header, payload, crc, link id, timestamp), first 6 bytes.
void signature(const SigningKey& key, const uint8_t* frame, size_t signed_len, uint8_t out[6]) {
    sha256_ctx ctx;
    sha256_init(&ctx);
    sha256_update(&ctx, sizeof key.secret, key.secret);
    sha256_update(&ctx, signed_len, frame);
    uint8_t digest[SHA256_DIGEST_SIZE];
    sha256_digest(&ctx, sizeof digest, digest);
    std::memcpy(out, digest, 6);
}

}  // namespace

uint16_t crc_accumulate(uint8_t byte, uint16_t crc) {
    uint8_t tmp = static_cast<uint8_t>(byte ^ (crc & 0xff));
    tmp = static_cast<uint8_t>(tmp ^ (tmp << 4));
    return static_cast<uint16_t>((crc >> 8) ^ (tmp << 8) ^ (tmp << 3) ^ (tmp >> 4));
}

uint16_t crc_x25(const uint8_t* data, size_t len, uint16_t crc) {
    for (size_t i = 0; i < len; ++i)
        crc = crc_accumulate(data[i], crc);
    return crc;
}

const MessageInfo* find_message(uint32_t id) {
    for (const auto& m : kMessages)
        if (m.id == id) return &m;
    return nullptr;
}

uint64_t signing_timestamp(uint64_t unix_us) {
    constexpr uint64_t k2015 = 1420070400ull * 1000000ull;
    return unix_us > k2015 ? (unix_us - k2015) / 10 : 0;
}

size_t pack(uint8_t* out, size_t cap, uint8_t seq, uint8_t sysid, uint8_t compid, uint32_t msgid,
            const uint8_t* payload, size_t len, const SigningKey* key, uint8_t link_id,
            uint64_t timestamp) {
    const MessageInfo* info = find_message(msgid);
    if (!info || len > kMaxPayload) return 0;
    while (len > 1 && payload[len - 1] == 0)
        --len;  // MAVLink 2 payload truncation
    const size_t total = kHeaderLen + len + 2 + (key ? kSignatureLen : 0);
    if (total > cap) return 0;
    out[0] = kStx;
    out[1] = static_cast<uint8_t>(len);
    out[2] = key ? kIncompatSigned : 0;
    out[3] = 0;
    out[4] = seq;
    out[5] = sysid;
    out[6] = compid;
    out[7] = static_cast<uint8_t>(msgid);
    out[8] = static_cast<uint8_t>(msgid >> 8);
    out[9] = static_cast<uint8_t>(msgid >> 16);
    std::memcpy(out + kHeaderLen, payload, len);
    uint16_t crc = crc_x25(out + 1, kHeaderLen - 1 + len);
    crc = crc_accumulate(info->crc_extra, crc);
    put_u16(out + kHeaderLen + len, crc);
    if (key) {
        uint8_t* sig = out + kHeaderLen + len + 2;
        sig[0] = link_id;
        for (int i = 0; i < 6; ++i)
            sig[1 + i] = static_cast<uint8_t>(timestamp >> (8 * i));
        signature(*key, out, kHeaderLen + len + 2 + 7, sig + 7);
    }
    return total;
}

size_t encode_heartbeat(const Heartbeat& h, uint8_t* p) {
    put_u32(p, h.custom_mode);
    p[4] = h.type;
    p[5] = h.autopilot;
    p[6] = h.base_mode;
    p[7] = h.system_status;
    p[8] = h.mavlink_version;
    return 9;
}

size_t encode_statustext(uint8_t severity, const char* text, size_t len, uint16_t id,
                         uint8_t chunk_seq, uint8_t* p) {
    p[0] = severity;
    std::memset(p + 1, 0, kStatusTextLen);
    std::memcpy(p + 1, text, len < kStatusTextLen ? len : kStatusTextLen);
    put_u16(p + 51, id);
    p[53] = chunk_seq;
    return 54;
}

size_t encode_odometry(const Odometry& o, uint8_t* p) {
    // Wire order: fields sorted by size (64-bit, then 32-bit, then 8-bit),
    // then the extension fields in declaration order.
    put_u64(p, o.time_usec);
    size_t k = 8;
    const float head[3] = {o.x, o.y, o.z};
    for (float f : head)
        put_f32(p + (k += 4) - 4, f);
    for (float f : o.q)
        put_f32(p + (k += 4) - 4, f);
    const float tail[6] = {o.vx, o.vy, o.vz, o.rollspeed, o.pitchspeed, o.yawspeed};
    for (float f : tail)
        put_f32(p + (k += 4) - 4, f);
    for (float f : o.pose_covariance)
        put_f32(p + (k += 4) - 4, f);
    for (float f : o.velocity_covariance)
        put_f32(p + (k += 4) - 4, f);
    p[k++] = o.frame_id;
    p[k++] = o.child_frame_id;
    p[k++] = o.reset_counter;                  // extension
    p[k++] = o.estimator_type;                 // extension
    p[k++] = static_cast<uint8_t>(o.quality);  // extension
    return k;
}

void decode_odometry(const uint8_t* p, Odometry& o) {
    o.time_usec = get_u64(p);
    size_t k = 8;
    for (float* f : {&o.x, &o.y, &o.z})
        *f = get_f32(p + (k += 4) - 4);
    for (float& f : o.q)
        f = get_f32(p + (k += 4) - 4);
    for (float* f : {&o.vx, &o.vy, &o.vz, &o.rollspeed, &o.pitchspeed, &o.yawspeed})
        *f = get_f32(p + (k += 4) - 4);
    for (float& f : o.pose_covariance)
        f = get_f32(p + (k += 4) - 4);
    for (float& f : o.velocity_covariance)
        f = get_f32(p + (k += 4) - 4);
    o.frame_id = p[k++];
    o.child_frame_id = p[k++];
    o.reset_counter = p[k++];
    o.estimator_type = p[k++];
    o.quality = static_cast<int8_t>(p[k++]);
}

void decode_statustext(const uint8_t* p, StatusText& s) {
    s.severity = p[0];
    s.len = strnlen(reinterpret_cast<const char*>(p + 1), kStatusTextLen);
    std::memcpy(s.text, p + 1, s.len);
    s.text[s.len] = '\0';
    s.id = get_u16(p + 51);
    s.chunk_seq = p[53];
}

bool decode_manual_control(const uint8_t* p, size_t len, ManualControl& m) {
    if (len < 11) return false;
    m.x = get_i16(p);
    m.y = get_i16(p + 2);
    m.z = get_i16(p + 4);
    m.r = get_i16(p + 6);
    m.buttons = static_cast<uint16_t>(p[8] | (p[9] << 8));
    m.target = p[10];
    return true;
}

bool Parser::push(uint8_t byte, Frame& out) {
    if (have_ == 0 && byte != kStx) {
        ++stats_.resyncs;
        return false;
    }
    buf_[have_++] = byte;
    return process(out);
}

void Parser::consume(size_t n) {
    std::memmove(buf_, buf_ + n, have_ - n);
    have_ -= n;
    // Skip to the next start marker.
    size_t k = 0;
    while (k < have_ && buf_[k] != kStx)
        ++k;
    stats_.resyncs += k;
    std::memmove(buf_, buf_ + k, have_ - k);
    have_ -= k;
}

bool Parser::end_of_packet(Frame& out) {
    while (have_ > 0) {
        ++stats_.truncated;
        consume(1);
        if (process(out)) return true;
    }
    return false;
}

bool Parser::process(Frame& out) {
    for (;;) {
        if (have_ < 3) return false;
        if (buf_[2] & ~kIncompatSigned) {
            ++stats_.bad_flags;
            consume(1);
            continue;
        }
        const size_t need =
            kHeaderLen + buf_[1] + 2 + ((buf_[2] & kIncompatSigned) ? kSignatureLen : 0);
        if (have_ < need) return false;
        const bool ok = finish(out);
        consume(ok ? need : 1);
        if (ok) return true;
    }
}

bool Parser::check_signature(uint8_t len, bool is_signed, uint8_t& link, uint64_t& ts) {
    if (!is_signed) {
        ++stats_.unsigned_rejected;
        return false;
    }
    const uint8_t* sig = buf_ + kHeaderLen + len + 2;
    link = sig[0];
    ts = 0;
    for (int i = 0; i < 6; ++i)
        ts |= static_cast<uint64_t>(sig[1 + i]) << (8 * i);
    // The stamp is checked before the signature: a stale or future one is
    // refused whatever the signature says, and costs no hashing.
    if (ts <= last_timestamp_[link]) {
        ++stats_.replayed;
        return false;
    }
    if (ts > max_timestamp_) {
        ++stats_.future;
        return false;
    }
    uint8_t expect[6];
    ++stats_.hashed;
    signature(*key_, buf_, kHeaderLen + len + 2 + 7, expect);
    // Compare every byte: the time taken must not tell how many matched.
    uint8_t diff = 0;
    for (int i = 0; i < 6; ++i)
        diff = static_cast<uint8_t>(diff | (expect[i] ^ sig[7 + i]));
    if (diff != 0) {
        ++stats_.bad_signature;
        return false;
    }
    last_timestamp_[link] = ts;
    return true;
}

bool Parser::finish(Frame& out) {
    const uint8_t len = buf_[1];
    const uint32_t msgid = buf_[7] | (buf_[8] << 8) | (static_cast<uint32_t>(buf_[9]) << 16);
    const MessageInfo* info = find_message(msgid);
    if (!info) {
        ++stats_.unknown_message;
        return false;
    }
    if (len > info->max_len || len == 0) {
        ++stats_.bad_length;
        return false;
    }
    uint16_t crc = crc_x25(buf_ + 1, kHeaderLen - 1 + len);
    crc = crc_accumulate(info->crc_extra, crc);
    const uint16_t got =
        static_cast<uint16_t>(buf_[kHeaderLen + len] | (buf_[kHeaderLen + len + 1] << 8));
    if (crc != got) {
        ++stats_.bad_crc;
        return false;
    }
    ++stats_.checked;
    if (prefilter_ && !prefilter_(prefilter_ctx_, msgid, buf_ + kHeaderLen, len)) {
        ++stats_.filtered;
        return false;
    }
    const bool is_signed = (buf_[2] & kIncompatSigned) != 0;
    uint8_t link = 0;
    uint64_t ts = 0;
    if (key_ && !check_signature(len, is_signed, link, ts)) return false;
    out.seq = buf_[4];
    out.sysid = buf_[5];
    out.compid = buf_[6];
    out.msgid = msgid;
    out.len = len;
    out.signed_frame = is_signed;
    out.link_id = link;
    out.timestamp = ts;
    std::memset(out.payload, 0, sizeof out.payload);
    std::memcpy(out.payload, buf_ + kHeaderLen, len);
    ++stats_.frames;
    return true;
}

}  // namespace suelo::mavlink
