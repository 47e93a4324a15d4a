// Logging to stderr, one line per message, journald-friendly: when stderr is
// the journal (JOURNAL_STREAM set) lines carry the <N> syslog prefix so
// journalctl keeps their priority. Messages are formatted on the stack and
// written with one write(2); nothing allocates.
//
// A message that can repeat at a high rate (a sensor NACK at 100 Hz) goes
// through the _RL macros: at most kBurst lines per call site per window, then
// one line saying how many were suppressed.
#pragma once

#include <atomic>
#include <cstdint>

namespace suelo::log {

enum class Level : int { kError = 3, kWarn = 4, kInfo = 6, kDebug = 7 };

void set_level(Level level);
Level level();
bool enabled(Level level);
// Parses "error", "warn", "info", "debug". Returns false for anything else.
bool parse_level(const char* text, Level& out);
const char* level_name(Level level);

// Where finished lines go (stderr by default). Tests capture them.
using Sink = void (*)(Level level, const char* line, void* user);
void set_sink(Sink sink, void* user);
// Monotonic ns for rate limiting (steady clock by default). Tests drive it.
using TimeSource = int64_t (*)();
void set_time_source(TimeSource source);

void write(Level level, const char* tag, const char* fmt, ...)
    __attribute__((format(printf, 3, 4)));

class RateLimit {
  public:
    static constexpr uint32_t kBurst = 5;
    static constexpr int64_t kWindowNs = 10'000'000'000;  // 10 s
    // True when this occurrence may be printed; *suppressed is then the
    // number swallowed since the last printed one.
    bool allow(int64_t now_ns, uint32_t* suppressed);

  private:
    std::atomic<int64_t> window_start_{INT64_MIN};
    std::atomic<uint32_t> in_window_{0};
    std::atomic<uint32_t> suppressed_{0};
};

void write_limited(RateLimit& rl, Level level, const char* tag, const char* fmt, ...)
    __attribute__((format(printf, 4, 5)));

}  // namespace suelo::log

#define SUELO_LOG(lvl, tag, ...)                                                    \
    do {                                                                            \
        if (::suelo::log::enabled(lvl)) ::suelo::log::write(lvl, tag, __VA_ARGS__); \
    } while (0)
#define LOG_ERROR(tag, ...) SUELO_LOG(::suelo::log::Level::kError, tag, __VA_ARGS__)
#define LOG_WARN(tag, ...) SUELO_LOG(::suelo::log::Level::kWarn, tag, __VA_ARGS__)
#define LOG_INFO(tag, ...) SUELO_LOG(::suelo::log::Level::kInfo, tag, __VA_ARGS__)
#define LOG_DEBUG(tag, ...) SUELO_LOG(::suelo::log::Level::kDebug, tag, __VA_ARGS__)

#define SUELO_LOG_RL(lvl, tag, ...)                                        \
    do {                                                                   \
        static ::suelo::log::RateLimit suelo_rl_;                          \
        if (::suelo::log::enabled(lvl))                                    \
            ::suelo::log::write_limited(suelo_rl_, lvl, tag, __VA_ARGS__); \
    } while (0)
#define LOG_ERROR_RL(tag, ...) SUELO_LOG_RL(::suelo::log::Level::kError, tag, __VA_ARGS__)
#define LOG_WARN_RL(tag, ...) SUELO_LOG_RL(::suelo::log::Level::kWarn, tag, __VA_ARGS__)
