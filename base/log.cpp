#include "base/log.h"

#include <unistd.h>

#include <chrono>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace suelo::log {
namespace {

std::atomic<int> g_level{static_cast<int>(Level::kInfo)};

int64_t steady_now() {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

void stderr_sink(Level level, const char* line, void*) {
    static const bool journal = std::getenv("JOURNAL_STREAM") != nullptr;
    char buf[600];
    int n;
    if (journal) {
        n = std::snprintf(buf, sizeof buf, "<%d>%s\n", static_cast<int>(level), line);
    } else {
        n = std::snprintf(buf, sizeof buf, "suelo %s %s\n", level_name(level), line);
    }
    if (n < 0) return;
    const size_t len =
        static_cast<size_t>(n) < sizeof buf ? static_cast<size_t>(n) : sizeof buf - 1;
    ssize_t ignored = ::write(STDERR_FILENO, buf, len);
    (void)ignored;
}

std::atomic<Sink> g_sink{stderr_sink};
std::atomic<void*> g_sink_user{nullptr};
std::atomic<TimeSource> g_time{steady_now};

void vwrite(Level level, const char* tag, uint32_t suppressed, const char* fmt, va_list ap) {
    char line[512];
    int n = std::snprintf(line, sizeof line, "%s: ", tag);
    if (n < 0) return;
    size_t used = static_cast<size_t>(n);
    if (used < sizeof line) {
        const int m = std::vsnprintf(line + used, sizeof line - used, fmt, ap);
        if (m > 0) used += static_cast<size_t>(m);
    }
    if (suppressed > 0 && used < sizeof line)
        std::snprintf(line + used, sizeof line - used, " (%u similar suppressed)", suppressed);
    g_sink.load()(level, line, g_sink_user.load());
}

}  // namespace

void set_level(Level level) {
    g_level.store(static_cast<int>(level));
}
Level level() {
    return static_cast<Level>(g_level.load());
}
bool enabled(Level level) {
    return static_cast<int>(level) <= g_level.load(std::memory_order_relaxed);
}

bool parse_level(const char* text, Level& out) {
    static const struct {
        const char* name;
        Level level;
    } kLevels[] = {{"error", Level::kError},
                   {"warn", Level::kWarn},
                   {"info", Level::kInfo},
                   {"debug", Level::kDebug}};
    for (const auto& l : kLevels) {
        if (std::strcmp(text, l.name) == 0) {
            out = l.level;
            return true;
        }
    }
    return false;
}

const char* level_name(Level level) {
    switch (level) {
        case Level::kError:
            return "E";
        case Level::kWarn:
            return "W";
        case Level::kInfo:
            return "I";
        case Level::kDebug:
            return "D";
    }
    return "?";
}

void set_sink(Sink sink, void* user) {
    g_sink_user.store(user);
    g_sink.store(sink ? sink : stderr_sink);
}

void set_time_source(TimeSource source) {
    g_time.store(source ? source : steady_now);
}

void write(Level level, const char* tag, const char* fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vwrite(level, tag, 0, fmt, ap);
    va_end(ap);
}

bool RateLimit::allow(int64_t now_ns, uint32_t* suppressed) {
    int64_t start = window_start_.load(std::memory_order_relaxed);
    if (start == INT64_MIN || now_ns - start >= kWindowNs) {
        // A new window; whoever wins the exchange resets the count.
        if (window_start_.compare_exchange_strong(start, now_ns, std::memory_order_relaxed))
            in_window_.store(0, std::memory_order_relaxed);
    }
    if (in_window_.fetch_add(1, std::memory_order_relaxed) < kBurst) {
        *suppressed = suppressed_.exchange(0, std::memory_order_relaxed);
        return true;
    }
    suppressed_.fetch_add(1, std::memory_order_relaxed);
    return false;
}

void write_limited(RateLimit& rl, Level level, const char* tag, const char* fmt, ...) {
    uint32_t suppressed = 0;
    if (!rl.allow(g_time.load()(), &suppressed)) return;
    va_list ap;
    va_start(ap, fmt);
    vwrite(level, tag, suppressed, fmt, ap);
    va_end(ap);
}

}  // namespace suelo::log
