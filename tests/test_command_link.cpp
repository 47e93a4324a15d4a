// Drive commands from the station: signed MANUAL_CONTROL accepted and
// mapped to (v, omega); unsigned, wrongly signed, replayed, malformed and
// misaddressed frames dropped and counted; a long randomized stream (the
// parser's fuzz test); the signing key file and its permission checks.
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "firmware/link/command_link.h"
#include "hal/emu/manual_clock.h"
#include "hal/fake/loopback_datagram.h"
#include "protocol/signing_key.h"
#include "tests/support/cmocka.h"
#include "tests/support/dataset.h"
#include "tests/support/util.h"

using namespace suelo;
using namespace suelo::mavlink;

namespace {

SigningKey key_of(uint8_t seed) {
    SigningKey k;
    for (int i = 0; i < 32; ++i)
        k.secret[i] = static_cast<uint8_t>(seed + 13 * i);
    return k;
}

std::vector<uint8_t> manual_control(int16_t x, int16_t r, uint8_t target, const SigningKey* key,
                                    uint64_t ts, uint32_t msgid = 69) {
    uint8_t payload[kMaxPayload] = {};
    // MANUAL_CONTROL wire order: x, y, z, r (int16), buttons (uint16), target.
    auto put16 = [&](int off, int v) {
        payload[off] = static_cast<uint8_t>(v);
        payload[off + 1] = static_cast<uint8_t>(v >> 8);
    };
    put16(0, x);
    put16(6, r);
    payload[10] = target;
    size_t len = 11;
    if (msgid == 0) len = encode_heartbeat(Heartbeat{}, payload);
    uint8_t frame[kMaxFrame];
    const size_t n = pack(frame, sizeof frame, 0, 255, 190, msgid, payload, len, key, 1, ts);
    return std::vector<uint8_t>(frame, frame + n);
}

// 2015-01-01 00:00 UTC (signing timestamp 0) in ns since 1970.
constexpr hal::TimeNs k2015 = 1420070400LL * hal::kNsPerSec;

// The robot's end of a loopback link; its UTC clock reads signing timestamp
// `now_ts` (10 us units), and each poll is one 20 ms link tick.
struct LinkRig {
    explicit LinkRig(const SigningKey* k, uint64_t now_ts = 5000, size_t queue = 256)
        : link(queue),
          utc(k2015 + static_cast<hal::TimeNs>(now_ts) * 10 * hal::kNsPerUs),
          cmd(link.a(), k, 1, 0.2, 2.0, utc) {}
    void send(const std::vector<uint8_t>& d) { link.b().send(d.data(), d.size()); }
    bool poll(drivers::DriveCommand& c) {
        t += 20 * hal::kNsPerMs;
        utc.advance(20 * hal::kNsPerMs);
        return cmd.poll(t, c);
    }
    hal::LoopbackLink link;
    hal::ManualClock utc;
    CommandLink cmd;
    hal::TimeNs t = 0;
};

}  // namespace

static void test_signed_manual_control_is_accepted(void**) {
    const SigningKey key = key_of(1);
    LinkRig rig(&key);
    drivers::DriveCommand c;
    assert_false(rig.poll(c));  // nothing waiting
    rig.send(manual_control(500, 250, 1, &key, 1000));
    assert_true(rig.poll(c));
    assert_float_equal(c.v, 0.1, 1e-12);       // half of 0.2 m/s
    assert_float_equal(c.omega, -0.5, 1e-12);  // r > 0 turns clockwise
    // Two in one poll: the newest wins.
    rig.send(manual_control(-1000, 0, 1, &key, 1001));
    rig.send(manual_control(0, -1000, 1, &key, 1002));
    assert_true(rig.poll(c));
    assert_float_equal(c.v, 0.0, 1e-12);
    assert_float_equal(c.omega, 2.0, 1e-12);
    const CommandStats s = rig.cmd.stats();
    assert_int_equal(s.accepted, 3);
    assert_int_equal(s.datagrams, 3);
    assert_int_equal(s.rejected(), 0);
}

static void test_bad_commands_are_dropped_and_counted(void**) {
    const SigningKey key = key_of(1), other = key_of(2);
    LinkRig rig(&key);
    drivers::DriveCommand c;
    rig.send(manual_control(500, 0, 1, nullptr, 0));    // unsigned
    rig.send(manual_control(500, 0, 1, &other, 2000));  // another key
    const auto good = manual_control(500, 0, 1, &key, 3000);
    rig.send(good);
    assert_true(rig.poll(c));
    rig.send(good);                                    // replayed as is
    rig.send(manual_control(500, 0, 1, &key, 2999));   // older timestamp
    rig.send(manual_control(500, 0, 7, &key, 3001));   // for system 7
    rig.send(manual_control(0, 0, 1, &key, 3002, 0));  // a signed HEARTBEAT
    auto flipped = manual_control(500, 0, 1, &key, 3003);
    flipped[12] ^= 0x10;  // a payload bit: the CRC fails
    rig.send(flipped);
    auto cut = manual_control(500, 0, 1, &key, 3004);
    cut.resize(cut.size() - 5);  // truncated
    rig.send(cut);
    const std::vector<uint8_t> junk = {0xfd, 0xff, 0x01, 0, 0, 0, 0, 0, 0, 0, 1, 2, 3};
    rig.send(junk);
    c = drivers::DriveCommand{9, 9};
    assert_false(rig.poll(c));
    assert_true(c.v == 9);  // untouched
    const CommandStats s = rig.cmd.stats();
    assert_int_equal(s.accepted, 1);
    assert_int_equal(s.unsigned_rejected, 1);
    assert_int_equal(s.bad_signature, 1);
    assert_int_equal(s.replayed, 2);
    assert_int_equal(s.wrong_target, 1);
    assert_int_equal(s.ignored, 1);
    assert_true(s.malformed >= 2);  // flipped and junk; the cut one too once resynced
    // After a restart, recordings from before the start time are refused.
    LinkRig fresh(&key);
    fresh.cmd.set_min_timestamp(3000);
    fresh.send(good);
    assert_false(fresh.poll(c));
    assert_int_equal(fresh.cmd.stats().replayed, 1);
}

// Issue 13.1: an empty datagram used to read as "nothing waiting" and end
// the tick's reading, so 200 of them a second starved the commands.
static void test_empty_datagrams_do_not_end_the_poll(void**) {
    const SigningKey key = key_of(1);
    LinkRig rig(&key);
    drivers::DriveCommand c;
    int polls_with_command = 0;
    for (int tick = 0; tick < 60; ++tick) {
        for (int k = 0; k < 3; ++k)
            rig.send({});  // empty datagrams ahead of the command
        rig.send(manual_control(static_cast<int16_t>(10 * tick), 0, 1, &key, 1000 + tick));
        rig.send({});
        if (rig.poll(c)) ++polls_with_command;
        assert_float_equal(c.v, 0.2 * 10 * tick / 1000.0, 1e-12);
    }
    assert_int_equal(polls_with_command, 60);
    const CommandStats s = rig.cmd.stats();
    assert_int_equal(s.accepted, 60);
    assert_int_equal(s.empty, 240);
    assert_int_equal(s.datagrams, 300);
    assert_int_equal(s.rejected(), 0);
}

// Issue 13.2: a flood of every kind of junk, 2000 datagrams per 20 ms tick
// (100000/s) with one valid command somewhere in each tick's batch. The old
// link read 64 datagrams a tick and let about one command in 30 through.
// Every valid one is accepted, every junk datagram is counted by kind, and
// only frames that could be valid are hashed.
static void test_flood_does_not_starve_commands(void**) {
    const SigningKey key = key_of(1), other = key_of(2);
    LinkRig rig(&key, 5000, 1 << 16);
    std::mt19937 rng(77);
    constexpr int kTicks = 60, kJunk = 2000;
    uint64_t forged_ts = 100000, garbage_bytes = 0;
    drivers::DriveCommand c;
    for (int tick = 0; tick < kTicks; ++tick) {
        const int at = static_cast<int>(rng() % kJunk);
        for (int k = 0; k < kJunk; ++k) {
            if (k == at)
                rig.send(manual_control(static_cast<int16_t>(tick * 10), 0, 1, &key, 1000 + tick));
            std::vector<uint8_t> d;
            switch (k % 5) {
                case 0:  // empty
                    break;
                case 1:  // garbage without a frame start
                    d.resize(1 + rng() % 100);
                    for (auto& b : d)
                        b = static_cast<uint8_t>(rng() % 0xfd);
                    garbage_bytes += d.size();
                    break;
                case 2:  // a fresh stamp, the wrong key: must be hashed to tell
                    d = manual_control(500, 0, 1, &other, ++forged_ts);
                    break;
                case 3:  // for another system
                    d = manual_control(500, 0, 7, &other, ++forged_ts);
                    break;
                default:  // another message
                    d = manual_control(0, 0, 1, nullptr, 0, 0);
                    break;
            }
            rig.send(d);
        }
        assert_true(rig.poll(c));
        assert_float_equal(c.v, 0.2 * tick * 10 / 1000.0, 1e-12);
    }
    const CommandStats s = rig.cmd.stats();
    constexpr uint64_t kEach = kTicks * kJunk / 5;
    assert_int_equal(s.accepted, kTicks);
    assert_int_equal(s.datagrams, kTicks * (kJunk + 1));
    assert_int_equal(s.empty, kEach);
    assert_int_equal(s.junk, kEach);
    assert_int_equal(s.junk_bytes, garbage_bytes);
    assert_int_equal(s.bad_signature, kEach);
    assert_int_equal(s.wrong_target, kEach);
    assert_int_equal(s.ignored, kEach);
    assert_int_equal(s.hashed, kTicks + kEach);  // the valid and the wrongly signed only
    assert_int_equal(s.capped_polls, 0);
    assert_int_equal(s.rate, (kJunk + 1) * 50);  // 2001 datagrams every 20 ms
    assert_true(s.flood);
    // The flood stops: the indicator clears after a quiet second.
    for (int tick = 0; tick < 100; ++tick)
        rig.poll(c);
    assert_int_equal(rig.cmd.stats().rate, 0);
    assert_false(rig.cmd.stats().flood);
}

// A flood larger than the cap is drained over several ticks, never
// starving the link loop, and says so.
static void test_flood_beyond_the_cap_is_bounded(void**) {
    const SigningKey key = key_of(1);
    LinkRig rig(&key, 5000, 1 << 16);
    for (int k = 0; k < CommandPolicy::kMaxDatagramsPerPoll + 10; ++k)
        rig.send({});
    rig.send(manual_control(300, 0, 1, &key, 1000));
    drivers::DriveCommand c;
    assert_false(rig.poll(c));
    CommandStats s = rig.cmd.stats();
    assert_int_equal(s.datagrams, CommandPolicy::kMaxDatagramsPerPoll);
    assert_int_equal(s.capped_polls, 1);
    assert_true(s.flood);
    assert_true(rig.poll(c));  // the rest, and the command, next tick
    assert_float_equal(c.v, 0.06, 1e-12);
    assert_int_equal(rig.cmd.stats().datagrams, CommandPolicy::kMaxDatagramsPerPoll + 11);
}

// Issue 13.3: one validly signed frame stamped 2^48-1 used to be accepted
// and make every later command `replayed` until a restart.
static void test_future_timestamp_does_not_lock_the_link(void**) {
    const SigningKey key = key_of(1);
    LinkRig rig(&key, 5000);  // each poll advances the clock by 2000 units first
    drivers::DriveCommand c;
    rig.send(manual_control(1000, 0, 1, &key, (1ull << 48) - 1));
    assert_false(rig.poll(c));
    assert_int_equal(rig.cmd.stats().future, 1);
    assert_int_equal(rig.cmd.stats().hashed, 0);  // refused before hashing
    for (int i = 0; i < 60; ++i) {
        rig.send(manual_control(static_cast<int16_t>(i), 0, 1, &key, 6000 + i));
        assert_true(rig.poll(c));
    }
    // The clock now reads 5000 + 61 * 2000 + 2000 at the next poll: a minute
    // ahead of that (6,000,000 units) is the last stamp accepted.
    const uint64_t next_now = 5000 + 62 * 2000;
    rig.send(manual_control(1, 0, 1, &key, next_now + CommandPolicy::kMaxAhead + 1));
    rig.send(manual_control(2, 0, 1, &key, next_now + CommandPolicy::kMaxAhead));
    assert_true(rig.poll(c));
    assert_float_equal(c.v, 0.2 * 2 / 1000.0, 1e-12);
    const CommandStats s = rig.cmd.stats();
    assert_int_equal(s.accepted, 61);
    assert_int_equal(s.future, 2);
    assert_int_equal(s.replayed, 0);
}

// The start-up rule (a link's first stamp at most a minute older than the
// robot's clock) is the command link's own now, so run and sim share it: a
// frame stamped in 2015 is refused on a clock reading 2026.
static void test_stale_timestamp_at_start_is_refused(void**) {
    const SigningKey key = key_of(1);
    const uint64_t now = mavlink::signing_timestamp(1781481600ull * 1000000ull);  // 2026-06-15
    LinkRig rig(&key, now);
    drivers::DriveCommand c;
    rig.send(manual_control(500, 0, 1, &key, 1));  // 2015-01-01
    rig.send(manual_control(500, 0, 1, &key, now - CommandPolicy::kMaxAge));
    assert_false(rig.poll(c));
    assert_int_equal(rig.cmd.stats().replayed, 2);
    rig.send(manual_control(400, 0, 1, &key, now - CommandPolicy::kMaxAge + 1));
    assert_true(rig.poll(c));
    assert_float_equal(c.v, 0.08, 1e-12);
}

// A failing socket ends the pass and is counted, never taken for "empty".
static void test_socket_errors_are_counted(void**) {
    struct Broken final : hal::Datagram {
        ssize_t send(const uint8_t*, size_t len) override { return static_cast<ssize_t>(len); }
        ssize_t receive(uint8_t*, size_t, hal::Endpoint*) override { return -EIO; }
    } broken;
    hal::ManualClock utc(k2015);
    const SigningKey key = key_of(1);
    CommandLink link(broken, &key, 1, 0.2, 2.0, utc);
    drivers::DriveCommand c;
    assert_false(link.poll(0, c));
    assert_false(link.poll(20 * hal::kNsPerMs, c));
    assert_int_equal(link.stats().socket_errors, 2);
    assert_int_equal(link.stats().datagrams, 0);
}

static void test_without_a_key_nothing_is_accepted(void**) {
    LinkRig rig(nullptr);
    const SigningKey zero{};
    drivers::DriveCommand c;
    rig.send(manual_control(500, 0, 1, nullptr, 0));
    rig.send(manual_control(500, 0, 1, &zero, 5));
    assert_false(rig.poll(c));
    assert_false(rig.cmd.enabled());
    assert_int_equal(rig.cmd.stats().accepted, 0);
    assert_int_equal(rig.cmd.stats().unsigned_rejected, 2);
}

// The fuzz test: 30000 datagrams of every kind, mixed at random. Exactly the
// valid, fresh, signed commands are accepted, each with its own values;
// nothing crashes (also under ASan/UBSan in make test-san).
static void test_randomized_stream(void**) {
    const SigningKey key = key_of(9), other = key_of(10);
    LinkRig rig(&key);
    std::mt19937 rng(1234);
    uint64_t ts = 10000;
    int expected = 0, accepted = 0;
    std::vector<std::vector<uint8_t>> sent_ok;
    for (int i = 0; i < 30000; ++i) {
        const int kind = static_cast<int>(rng() % 8);
        const int16_t x = static_cast<int16_t>(static_cast<int>(rng() % 2001) - 1000);
        std::vector<uint8_t> d;
        bool valid = false;
        switch (kind) {
            case 0:
            case 1:
                d = manual_control(x, 0, 1, &key, ++ts);
                valid = true;
                sent_ok.push_back(d);
                break;
            case 2: {  // flipped bits (at least one really changed)
                d = manual_control(x, 0, 1, &key, ++ts);
                const auto original = d;
                while (d == original)
                    for (int k = 1 + static_cast<int>(rng() % 3); k > 0; --k)
                        d[rng() % d.size()] ^= static_cast<uint8_t>(1u << (rng() % 8));
                break;
            }
            case 3:  // truncated
                d = manual_control(x, 0, 1, &key, ++ts);
                d.resize(rng() % d.size());
                break;
            case 4:  // random bytes, often starting like a frame
                d.resize(1 + rng() % 300);
                for (auto& b : d)
                    b = static_cast<uint8_t>(rng());
                if (rng() % 2) d[0] = kStx;
                break;
            case 5:  // a replay of an earlier good one
                if (!sent_ok.empty()) d = sent_ok[rng() % sent_ok.size()];
                break;
            case 6:
                d = manual_control(x, 0, 1, &other, ++ts);
                break;
            default:
                d = manual_control(x, 0, 1, nullptr, 0);
                break;
        }
        if (d.empty()) continue;
        rig.send(d);
        drivers::DriveCommand c;
        const bool got = rig.poll(c);
        if (valid) {
            ++expected;
            // Garbage before it in the parser's buffer never hides it... the
            // datagram itself is whole, so it must come out, with its value.
            assert_true(got);
            assert_float_equal(c.v, 0.2 * x / 1000.0, 1e-12);
        }
        if (got) ++accepted;
        if (!valid) {
            if (got) std::printf("# kind %d accepted\n", kind);
            assert_false(got);  // the signature covers every byte but the marker
        }
    }
    assert_int_equal(accepted, expected);
    const CommandStats s = rig.cmd.stats();
    assert_int_equal(s.accepted, static_cast<uint64_t>(expected));
    assert_true(s.replayed > 1000);
    assert_true(s.bad_signature > 1000);
    assert_true(s.unsigned_rejected > 1000);
    assert_true(s.malformed > 1000);
    std::printf(
        "# %d accepted of %llu datagrams; rejected: %llu unsigned, %llu bad signature, "
        "%llu replayed, %llu malformed\n",
        expected, static_cast<unsigned long long>(s.datagrams),
        static_cast<unsigned long long>(s.unsigned_rejected),
        static_cast<unsigned long long>(s.bad_signature),
        static_cast<unsigned long long>(s.replayed), static_cast<unsigned long long>(s.malformed));
}

static void test_signing_key_file(void**) {
    test::TempDir dir;
    const std::string path = dir.file("key");
    std::string error;
    SigningKey k;
    assert_int_equal(load_signing_key(path, k, error), -ENOENT);
    assert_true(test::contains(error, "cannot open the signing key"));
    assert_int_equal(create_signing_key(path, error), 0);
    struct stat st {};
    assert_int_equal(stat(path.c_str(), &st), 0);
    assert_int_equal(st.st_mode & 07777, 0600);
    assert_int_equal(create_signing_key(path, error), -EEXIST);  // never overwritten
    assert_int_equal(load_signing_key(path, k, error), 0);
    const std::string text = test::read_file(path);
    char hex[3];
    std::snprintf(hex, sizeof hex, "%02x", k.secret[31]);
    assert_true(text.compare(62, 2, hex) == 0);
    // Readable by others: refused, with the fix in the message.
    assert_int_equal(chmod(path.c_str(), 0644), 0);
    assert_int_equal(load_signing_key(path, k, error), -EPERM);
    assert_true(test::contains(error, "mode 0644"));
    assert_true(test::contains(error, "chmod 600"));
    // Malformed contents.
    const std::string bad = dir.file("bad");
    test::write_file(bad, "abcd\n");
    chmod(bad.c_str(), 0600);
    assert_int_equal(load_signing_key(bad, k, error), -EINVAL);
    assert_true(test::contains(error, "64 hex digits"));
    test::write_file(bad, std::string(63, 'a') + "g");
    assert_int_equal(load_signing_key(bad, k, error), -EINVAL);
    assert_true(test::contains(error, "not a hex digit at character 64"));
    assert_int_equal(load_signing_key(dir.path(), k, error), -EINVAL);  // a directory
    assert_true(test::contains(error, "this is a directory"));
    // Issue 13.13: an all-zero key is no secret.
    test::write_file(bad, std::string(64, '0') + "\n");
    assert_int_equal(load_signing_key(bad, k, error), -EINVAL);
    assert_true(test::contains(error, "all zeros"));
    // A key followed by anything past 80 bytes is not a key file (found by
    // fuzzing: tests/fuzz/found/signing_key/junk-after-80-bytes).
    test::write_file(bad, std::string(64, 'a') + std::string(16, '\n') + "junk");
    assert_int_equal(load_signing_key(bad, k, error), -EINVAL);
    assert_true(test::contains(error, "84 bytes"));
    test::write_file(bad, std::string(64, 'a') + std::string(16, '\n'));
    assert_int_equal(load_signing_key(bad, k, error), 0);
    // A symbolic link is refused (O_NOFOLLOW), saying so.
    const std::string link = dir.file("link");
    assert_int_equal(symlink(path.c_str(), link.c_str()), 0);
    assert_int_equal(load_signing_key(link, k, error), -ELOOP);
    assert_true(test::contains(error, "symbolic link"));
}

// Issue 13.4: a FIFO as the key file used to hang start-up in open() (with
// SIGINT/SIGTERM blocked). Loaded in a child that an alarm ends after 5 s,
// so the old behaviour fails the test instead of hanging it.
static void test_signing_key_fifo_is_refused_at_once(void**) {
    test::TempDir dir;
    const std::string fifo = dir.file("key");
    assert_int_equal(mkfifo(fifo.c_str(), 0600), 0);
    const pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        alarm(5);
        SigningKey k;
        std::string error;
        const int r = load_signing_key(fifo, k, error);
        _exit(r == -EINVAL && test::contains(error, "must be a regular file; this is a FIFO") ? 0
                                                                                              : 1);
    }
    int status = 0;
    assert_int_equal(waitpid(pid, &status, 0), pid);
    assert_true(WIFEXITED(status));  // not killed by the alarm
    assert_int_equal(WEXITSTATUS(status), 0);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_signed_manual_control_is_accepted),
        cmocka_unit_test(test_bad_commands_are_dropped_and_counted),
        cmocka_unit_test(test_empty_datagrams_do_not_end_the_poll),
        cmocka_unit_test(test_flood_does_not_starve_commands),
        cmocka_unit_test(test_flood_beyond_the_cap_is_bounded),
        cmocka_unit_test(test_future_timestamp_does_not_lock_the_link),
        cmocka_unit_test(test_stale_timestamp_at_start_is_refused),
        cmocka_unit_test(test_socket_errors_are_counted),
        cmocka_unit_test(test_without_a_key_nothing_is_accepted),
        cmocka_unit_test(test_randomized_stream),
        cmocka_unit_test(test_signing_key_file),
        cmocka_unit_test(test_signing_key_fifo_is_refused_at_once),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
