// The command link under a UDP flood on loopback, with the real socket and
// clock: a flooder sends junk as fast as it can (empty datagrams, garbage
// without a frame start, or MANUAL_CONTROL signed with the wrong key) while a
// "station" sends 60 valid signed commands at 10 Hz. The link reads either
// on a receiver thread that waits on the socket (as the Robot's "cmdrx"
// loop does) or only once per 20 ms link tick ("tick", for comparison).
// Numbers only, no pass/fail.
//   bench_command_flood [empty|garbage|wrongkey|none ...]
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "firmware/link/command_link.h"
#include "hal/linux/clock_linux.h"
#include "hal/linux/sys.h"
#include "hal/linux/udp_socket.h"

using namespace suelo;

namespace {

mavlink::SigningKey key_of(uint8_t seed) {
    mavlink::SigningKey k;
    for (int i = 0; i < 32; ++i)
        k.secret[i] = static_cast<uint8_t>(seed + 13 * i);
    return k;
}

size_t command(uint8_t* frame, const mavlink::SigningKey& key, uint64_t ts, int16_t x) {
    uint8_t payload[mavlink::kMaxPayload] = {};
    payload[0] = static_cast<uint8_t>(x);
    payload[1] = static_cast<uint8_t>(x >> 8);
    payload[10] = 1;
    return mavlink::pack(frame, mavlink::kMaxFrame, 0, 255, 190, 69, payload, 11, &key, 1, ts);
}

// The flood until `stop`: datagrams of `kind` (none, garbage, wrongkey) as
// fast as the socket takes them. Returns how many were sent.
uint64_t flood(hal::UdpSocket& flooder, const std::string& kind, const mavlink::SigningKey& other,
               const hal::Clock& utc, const std::atomic<bool>& stop) {
    uint8_t buf[mavlink::kMaxFrame];
    size_t n = 0;
    uint64_t ts = mavlink::signing_timestamp(static_cast<uint64_t>(utc.now() / 1000));
    if (kind == "garbage") {
        n = 64;
        for (size_t i = 0; i < n; ++i)
            buf[i] = static_cast<uint8_t>((i * 37) % 0xfd);
    }
    uint64_t sent = 0;
    while (!stop.load(std::memory_order_relaxed)) {
        if (kind == "none") {
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
            continue;
        }
        if (kind == "wrongkey") n = command(buf, other, ++ts, 500);
        if (flooder.send(buf, n) >= 0) ++sent;
    }
    return sent;
}

// The station's 60 signed commands, one every 100 ms.
void send_commands(hal::UdpSocket& station, const mavlink::SigningKey& key, hal::Clock& clock,
                   const hal::Clock& utc, std::atomic<int>& commands_sent) {
    uint8_t buf[mavlink::kMaxFrame];
    hal::TimeNs next = clock.now();
    for (int i = 0; i < 60; ++i) {
        next += 100 * hal::kNsPerMs;
        clock.sleep_until(next);
        const uint64_t ts = mavlink::signing_timestamp(static_cast<uint64_t>(utc.now() / 1000));
        const size_t n = command(buf, key, ts, static_cast<int16_t>(i + 1));
        if (station.send(buf, n) == static_cast<ssize_t>(n)) ++commands_sent;
    }
}

// The robot's 50 Hz drive tick until the commands are sent (and 100 ms
// more), 10 s at most: the link polled on the tick, or its commands taken
// from the receiver thread. Returns the worst tick's time.
hal::TimeNs drive_ticks(CommandLink& link, hal::Clock& clock, bool receiver_thread,
                        const std::atomic<int>& commands_sent, hal::TimeNs t0) {
    hal::TimeNs next = t0, worst = 0;
    while (commands_sent.load() < 60 || clock.now() < next + 100 * hal::kNsPerMs) {
        next += 20 * hal::kNsPerMs;
        clock.sleep_until(next);
        drivers::DriveCommand c;
        const hal::TimeNs a = clock.now();
        if (receiver_thread)
            link.take(c);
        else
            link.poll(a, c);
        worst = std::max(worst, clock.now() - a);
        if (clock.now() - t0 > 10 * hal::kNsPerSec) break;
    }
    return worst;
}

void print_row(const std::string& kind, bool receiver_thread, const CommandStats& s,
               uint64_t flood_sent, int commands_sent, double secs, hal::TimeNs worst) {
    std::printf(
        "%-6s %-9s offered %8.0f/s  read %8.0f/s  accepted %2llu of %d  worst tick %.2f ms  "
        "(empty %llu junk %llu badsig %llu hashed %llu capped %llu)\n",
        receiver_thread ? "thread" : "tick", kind.c_str(), static_cast<double>(flood_sent) / secs,
        static_cast<double>(s.datagrams) / secs, static_cast<unsigned long long>(s.accepted),
        commands_sent, 1e-6 * static_cast<double>(worst), static_cast<unsigned long long>(s.empty),
        static_cast<unsigned long long>(s.junk), static_cast<unsigned long long>(s.bad_signature),
        static_cast<unsigned long long>(s.hashed), static_cast<unsigned long long>(s.capped_polls));
}

void run(const std::string& kind, bool receiver_thread) {
    hal::Sys& sys = hal::linux_sys();
    hal::LinuxClock clock;
    hal::RealtimeClock utc;
    const hal::Endpoint lo{0x7f000001, 0};
    hal::UdpSocket robot(sys), station(sys), flooder(sys);
    if (robot.open(lo, hal::Endpoint{0x7f000001, 9}) < 0) return;
    station.open(lo, robot.local());
    flooder.open(lo, robot.local());
    const mavlink::SigningKey key = key_of(1), other = key_of(2);
    CommandLink link(robot, &key, 1, 0.2, 2.0, utc);

    std::atomic<bool> stop{false}, stop_rx{false};
    std::atomic<uint64_t> flood_sent{0};
    std::atomic<int> commands_sent{0};
    std::thread flooding([&] { flood_sent.store(flood(flooder, kind, other, utc, stop)); });
    std::thread sender([&] { send_commands(station, key, clock, utc, commands_sent); });
    std::thread receiver;
    if (receiver_thread)
        receiver = std::thread([&] {
            while (!stop_rx.load(std::memory_order_relaxed))
                if (link.receive(clock.now()) == 0) robot.wait(100 * hal::kNsPerMs);
        });
    const hal::TimeNs t0 = clock.now();
    const hal::TimeNs worst = drive_ticks(link, clock, receiver_thread, commands_sent, t0);
    stop.store(true);
    sender.join();
    flooding.join();
    stop_rx.store(true);
    if (receiver.joinable()) receiver.join();
    print_row(kind, receiver_thread, link.stats(), flood_sent.load(), commands_sent.load(),
              1e-9 * static_cast<double>(clock.now() - t0), worst);
}

}  // namespace

int main(int argc, char** argv) {
    std::vector<std::string> kinds;
    for (int i = 1; i < argc; ++i)
        kinds.emplace_back(argv[i]);
    if (kinds.empty()) kinds = {"none", "empty", "garbage", "wrongkey"};
    for (const bool thread : {false, true})
        for (const auto& k : kinds)
            run(k, thread);
    return 0;
}
