// The kernel test's GPIO check (tests/kernel/run.sh, inside the VM): the
// firmware's libgpiod backend (hal/linux/gpio_gpiod) on the virt machine's
// PL061, each level read back from the kernel's own view of the chip
// (debugfs), then `suelo motors-off` (the command the service runs after the
// firmware exits) on lines left high, read back as they are.
//   kt_gpio CHIP SUELO MOTORS_CONFIG
// Levels are printed as bit masks, bit i for the i-th line of kOffsets.
#include <gpiod.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>

#include "hal/linux/gpio_gpiod.h"

namespace suelo::kt {
namespace {

// IN1..IN4, ENA, ENB (tests/kernel/motors.conf). Line 3 is the virt
// machine's power button (gpio-keys), so it is left out.
constexpr int kLines = 6;
constexpr unsigned kOffsets[kLines] = {0, 1, 2, 4, 5, 6};

int index_of(int offset) {
    for (int i = 0; i < kLines; ++i)
        if (static_cast<int>(kOffsets[i]) == offset) return i;
    return -1;
}

void report(bool ok, const char* check, const std::string& detail) {
    std::printf("KT: %s gpio-%s %s\n", ok ? "pass" : "fail", check, detail.c_str());
    std::fflush(stdout);
}

// The levels of the requested lines as /sys/kernel/debug/gpio lists them
// (" gpio-512 (   |suelo   ) out hi"): bit i for kOffsets[i], -1 when a
// line is missing or not an output.
int debugfs_levels(const std::string& chip) {
    std::ifstream f("/sys/kernel/debug/gpio");
    std::string line;
    int base = -1, levels = 0, seen = 0;
    while (std::getline(f, line)) {
        if (line.rfind(chip + ":", 0) == 0) {
            const size_t at = line.find("GPIOs ");
            base = at == std::string::npos ? -1 : std::atoi(line.c_str() + at + 6);
            continue;
        }
        if (base < 0 || line.rfind(" gpio-", 0) != 0) {
            if (!line.empty() && line[0] != ' ') base = -1;  // the next chip
            continue;
        }
        const int offset = index_of(std::atoi(line.c_str() + 6) - base);
        if (offset < 0 || line.find(") out ") == std::string::npos) continue;
        seen |= 1 << offset;
        if (line.find(") out hi") != std::string::npos) levels |= 1 << offset;
    }
    return seen == (1 << kLines) - 1 ? levels : -1;
}

// The lines' levels read as they are (not driven, not turned into inputs).
int levels_as_is(const std::string& chip) {
    gpiod_chip* c = gpiod_chip_open_lookup(chip.c_str());
    if (!c) return -1;
    int levels = 0;
    for (int i = 0; i < kLines && levels >= 0; ++i) {
        gpiod_line* l = gpiod_chip_get_line(c, kOffsets[i]);
        gpiod_line_request_config cfg{"kt_gpio", GPIOD_LINE_REQUEST_DIRECTION_AS_IS, 0};
        if (!l || gpiod_line_request(l, &cfg, 0) < 0) {
            levels = -1;
            break;
        }
        const int v = gpiod_line_get_value(l);
        levels = v < 0 ? -1 : levels | (v << i);
        gpiod_line_release(l);
    }
    gpiod_chip_close(c);
    return levels;
}

bool drive(hal::GpiodOutput (&lines)[kLines], int pattern) {
    for (int i = 0; i < kLines; ++i)
        if (lines[i].set((pattern >> i) & 1) < 0) return false;
    return true;
}

int check(const std::string& chip, const char* suelo, const char* config) {
    {
        hal::GpiodOutput lines[kLines];
        for (int i = 0; i < kLines; ++i) {
            if (const int r = lines[i].open(chip, kOffsets[i], false, "suelo"); r < 0) {
                report(false, "open",
                       chip + " line " + std::to_string(kOffsets[i]) + ": " + std::strerror(-r));
                return 1;
            }
        }
        int bad = 0;
        std::string seen;
        for (int pattern : {0x00, 0x15, 0x2a, 0x3f, 0x09, 0x00, 0x3f}) {
            const int got = drive(lines, pattern) ? debugfs_levels(chip) : -2;
            if (got != pattern) ++bad;
            seen += " " + std::to_string(pattern) + "->" + std::to_string(got);
        }
        report(bad == 0, "levels", "driven->read back (debugfs):" + seen);
    }  // released with every line high, as a crashed firmware leaves them
    const int left = levels_as_is(chip);
    const std::string cmd = std::string(suelo) + " motors-off --config " + config;
    const int rc = std::system(cmd.c_str());
    const int after = levels_as_is(chip);
    report(left == 0x3f && rc == 0 && after == 0, "motors-off",
           "lines left at " + std::to_string(left) + ", suelo motors-off exit " +
               std::to_string(rc) + ", then " + std::to_string(after));
    return 0;
}

}  // namespace
}  // namespace suelo::kt

int main(int argc, char** argv) {
    if (argc != 4) {
        std::fprintf(stderr, "usage: kt_gpio CHIP SUELO MOTORS_CONFIG\n");
        return 2;
    }
    return suelo::kt::check(argv[1], argv[2], argv[3]);
}
