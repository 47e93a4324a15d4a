// The robot's drive-command link (firmware/command_link.h): CommandLink::poll
// over the loopback datagram link, with and without a signing key.
// Input: a flags byte, [6-byte minimum timestamp], then datagrams, each a
// 2-byte little-endian length and its bytes.
//   bit 0: the link has the signing key (without it nothing is accepted)
//   bit 1: fix CRCs and signatures first (fuzz_support.h)
//   bit 2: set_min_timestamp() from the next 6 bytes
// Checks: poll() returns true exactly when it accepted a command, the
// command is within the configured limits, nothing is accepted without a
// key, and every datagram sent is read and counted.
#include <cmath>
#include <vector>

#include "firmware/link/command_link.h"
#include "hal/emu/manual_clock.h"
#include "hal/fake/loopback_datagram.h"
#include "tests/fuzz/fuzz_support.h"

using namespace suelo;

namespace {

constexpr uint8_t kSysid = 1;
constexpr double kMaxSpeed = 0.15, kMaxTurn = 1.5;
constexpr size_t kMaxDatagrams = 256;
// The robot's UTC clock: 30 s after the signing epoch (2015-01-01), so the
// small timestamps the seeds carry fall inside the policy's window.
constexpr hal::TimeNs kUtc = (1420070400LL + 30) * hal::kNsPerSec;

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    fuzz::Input in(data, size);
    const uint8_t flags = in.u8();
    const mavlink::SigningKey k = fuzz::test_key();
    const mavlink::SigningKey* key = (flags & 1) ? &k : nullptr;
    hal::LoopbackLink link(kMaxDatagrams);
    hal::ManualClock utc(kUtc);
    CommandLink cmd(link.a(), key, kSysid, kMaxSpeed, kMaxTurn, utc);
    if (flags & 4) cmd.set_min_timestamp(in.u48());

    size_t sent = 0;
    while (!in.empty() && sent < kMaxDatagrams) {
        size_t len = 0;
        const uint8_t* bytes = in.bytes(in.u16(), len);
        // Empty datagrams are sent too: they used to end poll() as if nothing
        // were waiting (tests/fuzz/found/command_link/empty-datagram, fixed).
        std::vector<uint8_t> d(bytes, bytes + len);
        if (flags & 2) fuzz::fix_frames(d.data(), d.size(), key);
        FUZZ_CHECK(link.b().send(d.data(), d.size()) == static_cast<ssize_t>(d.size()));
        ++sent;
    }

    // Poll as the link loop does until everything sent has been read.
    const size_t calls = sent / CommandPolicy::kMaxDatagramsPerPoll + 2;
    for (size_t i = 0; i < calls; ++i) {
        const uint64_t before = cmd.stats().accepted;
        drivers::DriveCommand out;
        utc.advance(20 * hal::kNsPerMs);
        const bool got = cmd.poll(static_cast<hal::TimeNs>(i) * 20 * hal::kNsPerMs, out);
        const CommandStats s = cmd.stats();
        FUZZ_CHECK(got == (s.accepted > before));
        if (got) {
            FUZZ_CHECK(std::isfinite(out.v) && std::fabs(out.v) <= kMaxSpeed);
            FUZZ_CHECK(std::isfinite(out.omega) && std::fabs(out.omega) <= kMaxTurn);
        }
    }
    const CommandStats s = cmd.stats();
    if (!key) FUZZ_CHECK(s.accepted == 0);
    FUZZ_CHECK(s.datagrams == sent);
    return 0;
}
