// The kernel test's I2C check (tests/kernel/run.sh, inside the VM): the
// firmware's i2c-dev backend (hal/linux/i2c_linux) on the i2c-diolan-u2c
// adapter that kt_i2c_gadget serves: each chip's identity read with one
// I2C_RDWR (register pointer, then the read), the chips powered on by
// register writes, a burst of each one's status and data registers with the
// values the gadget samples, READS register reads in a row all right, and
// an address nobody answers (NAK: ENXIO, not retried).
//   kt_i2c BUS [READS]
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "hal/linux/i2c_linux.h"
#include "hal/linux/sys.h"

namespace {

using suelo::hal::LinuxI2cBus;

void report(bool ok, const char* check, const std::string& detail) {
    std::printf("KT: %s i2c-%s %s\n", ok ? "pass" : "fail", check, detail.c_str());
    std::fflush(stdout);
}

std::string hex(const uint8_t* b, size_t n) {
    std::string s;
    char h[4];
    for (size_t i = 0; i < n; ++i) {
        std::snprintf(h, sizeof h, "%02x", b[i]);
        s += (i ? " " : "") + std::string(h);
    }
    return s;
}

double ms_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// Reads n registers from reg (bit 7: auto-increment) and compares them.
bool expect(LinuxI2cBus& bus, const char* check, uint8_t address, uint8_t reg, const uint8_t* want,
            size_t n) {
    uint8_t got[8] = {};
    const auto t0 = std::chrono::steady_clock::now();
    const int r = bus.transfer(address, &reg, 1, got, n);
    const bool ok = r == 0 && std::memcmp(got, want, n) == 0;
    char detail[160];
    std::snprintf(detail, sizeof detail, "0x%02x reg 0x%02x: %s (want %s, %s) in %.1f ms", address,
                  reg, hex(got, n).c_str(), hex(want, n).c_str(), r < 0 ? std::strerror(-r) : "ok",
                  ms_since(t0));
    report(ok, check, detail);
    return ok;
}

bool write_reg(LinuxI2cBus& bus, uint8_t address, uint8_t reg, uint8_t value) {
    const uint8_t tx[2] = {reg, value};
    return bus.transfer(address, tx, 2, nullptr, 0) == 0;
}

// Identity and reset registers, read over and over: a lost register pointer
// or a mixed-up answer shows as a wrong value; at most 1 % may fail.
void many_reads(LinuxI2cBus& bus, int reads) {
    struct Probe {
        uint8_t address, reg, want;
    } probes[] = {{0x6b, 0x0f, 0xd7}, {0x1e, 0x0a, 0x48}, {0x19, 0x20, 0x57}, {0x1e, 0x0c, 0x33}};
    int wrong = 0, errors = 0;
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < reads; ++i) {
        const Probe& p = probes[i % 4];
        uint8_t v = 0;
        if (bus.transfer(p.address, &p.reg, 1, &v, 1) < 0)
            ++errors;
        else if (v != p.want)
            ++wrong;
    }
    char detail[160];
    std::snprintf(detail, sizeof detail,
                  "%d register reads: %d wrong, %d failed, %.1f ms a read (%llu retries)", reads,
                  wrong, errors, ms_since(t0) / reads,
                  static_cast<unsigned long long>(bus.stats().retries));
    // A wrong value is the bridge or the driver mixing transfers up: none
    // allowed. A failed one is the driver's 100 ms timeout with qemu
    // descheduled that long, three times over (the backend retries): the
    // firmware counts and survives those; a few per thousand are allowed.
    report(wrong == 0 && errors * 100 <= reads, "reads", detail);
}

}  // namespace

int main(int argc, char** argv) {
    using namespace suelo;
    if (argc != 2 && argc != 3) {
        std::fprintf(stderr, "usage: kt_i2c BUS [READS]\n");
        return 2;
    }
    LinuxI2cBus bus(hal::linux_sys(), argv[1]);
    if (const int r = bus.open(); r < 0) {
        report(false, "open", std::string(argv[1]) + ": " + std::strerror(-r));
        return 1;
    }
    // L3GD20H WHO_AM_I 0x0f = 0xd7; the LSM303DLHC's identity IRA..IRC_REG_M
    // = "H43" (the magnetometer steps its pointer by itself); its
    // accelerometer's CTRL_REG1_A 0x20 resets to 0x07.
    const uint8_t gyro_id[] = {0xd7}, mag_id[] = {0x48, 0x34, 0x33}, accel_reset[] = {0x07};
    expect(bus, "gyro-who-am-i", 0x6b, 0x0f, gyro_id, 1);
    expect(bus, "lsm303-identity", 0x1e, 0x0a, mag_id, 3);
    expect(bus, "accel-ctrl1-reset", 0x19, 0x20, accel_reset, 1);
    // Powered on (gyro 0x0f: 95 Hz, axes on; accel 0x57: 100 Hz, axes on),
    // then a burst from the status register: ZYXDA and X, Y, Z low byte first
    // as kt_i2c_gadget samples them (10, -20, 30 and 160, -320, 16000).
    report(write_reg(bus, 0x6b, 0x20, 0x0f) && write_reg(bus, 0x19, 0x20, 0x57), "power-on",
           "CTRL1 writes to 0x6b and 0x19");
    usleep(50000);
    const uint8_t gyro[] = {0x08, 0x0a, 0x00, 0xec, 0xff, 0x1e, 0x00};
    const uint8_t accel[] = {0x08, 0xa0, 0x00, 0xc0, 0xfe, 0x80, 0x3e};
    expect(bus, "gyro-burst", 0x6b, 0x27 | 0x80, gyro, 7);
    expect(bus, "accel-burst", 0x19, 0x27 | 0x80, accel, 7);
    many_reads(bus, argc == 3 ? std::atoi(argv[2]) : 200);
    uint8_t reg = 0, v = 0;
    const int r = bus.transfer(0x50, &reg, 1, &v, 1);
    report(r == -ENXIO, "nak", std::string("0x50 (nobody): ") + std::strerror(-r));
    return 0;
}
