// The MAVLink 2 parser (firmware/mavlink.h) on one datagram of any bytes.
// Input: a flags byte, [6-byte minimum timestamp], then the datagram.
//   bit 0: the parser has the signing key (only signed frames pass)
//   bit 1: fix CRCs and signatures first (fuzz_support.h), so the fuzzer
//          gets past them to lengths, timestamps and payloads
//   bit 2: set_min_timestamp() from the next 6 bytes
// Checks: every accepted frame is a known message of a valid length, its
// payload is zero past its length, a keyed parser accepts signed frames only
// with strictly growing timestamps per link, MANUAL_CONTROL decodes, and
// packing the frame again parses back to the same frame.
#include <cstring>
#include <vector>

#include "protocol/mavlink.h"
#include "tests/fuzz/fuzz_support.h"

using namespace suelo;
using namespace suelo::mavlink;

namespace {

bool same_frame(const Frame& a, const Frame& b) {
    return a.seq == b.seq && a.sysid == b.sysid && a.compid == b.compid && a.msgid == b.msgid &&
           std::memcmp(a.payload, b.payload, sizeof a.payload) == 0;
}

void check_round_trip(const Frame& f, const SigningKey* key) {
    uint8_t wire[kMaxFrame];
    // Signed again with its own link id and timestamp, for a fresh parser.
    const size_t n = pack(wire, sizeof wire, f.seq, f.sysid, f.compid, f.msgid, f.payload, f.len,
                          key, f.link_id, f.timestamp);
    FUZZ_CHECK(n > 0);
    Parser again(key);
    int frames = 0;
    again.datagram(wire, n, [&](const Frame& g) {
        ++frames;
        FUZZ_CHECK(same_frame(f, g));
        // pack() drops trailing zeros: never longer than what came in.
        FUZZ_CHECK(g.len <= f.len);
    });
    FUZZ_CHECK(frames == 1);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    fuzz::Input in(data, size);
    const uint8_t flags = in.u8();
    const SigningKey k = fuzz::test_key();
    const SigningKey* key = (flags & 1) ? &k : nullptr;
    Parser parser(key);
    uint64_t min_ts = 0;
    if (flags & 4) {
        min_ts = in.u48();
        parser.set_min_timestamp(min_ts);
    }
    size_t len = 0;
    const uint8_t* bytes = in.bytes(in.left(), len);
    std::vector<uint8_t> dgram(bytes, bytes + len);
    if (flags & 2) fuzz::fix_frames(dgram.data(), dgram.size(), key);

    uint64_t accepted = 0;
    uint64_t last_ts[256] = {};
    parser.datagram(dgram.data(), dgram.size(), [&](const Frame& f) {
        ++accepted;
        const MessageInfo* info = find_message(f.msgid);
        FUZZ_CHECK(info != nullptr);
        FUZZ_CHECK(f.len >= 1 && f.len <= info->max_len);
        for (size_t i = f.len; i < kMaxPayload; ++i)
            FUZZ_CHECK(f.payload[i] == 0);
        if (key) {
            FUZZ_CHECK(f.signed_frame);
            FUZZ_CHECK(f.timestamp > min_ts && f.timestamp > last_ts[f.link_id]);
            last_ts[f.link_id] = f.timestamp;
        }
        if (f.msgid == 69) {
            ManualControl mc;
            FUZZ_CHECK(decode_manual_control(f.payload, f.len, mc) == (f.len >= 11));
        }
        check_round_trip(f, key);
    });
    const ParserStats& s = parser.stats();
    FUZZ_CHECK(s.frames == accepted);
    // Every byte is either in an accepted frame, skipped, or the start of a
    // rejected frame: the parser never accepts more frames than fit.
    FUZZ_CHECK(accepted * (kHeaderLen + 3) <= dgram.size());
    return 0;
}
