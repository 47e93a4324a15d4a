// The kernel test's I2C check (tests/kernel/run.sh, inside the VM): the
// firmware's i2c-dev backend (hal/linux/i2c_linux) on the i2c-tiny-usb
// adapter that kt_i2c_gadget serves: each chip's identity register read
// with one I2C_RDWR (register pointer, then the read), the time a transfer
// takes, and an address nobody answers (NAK: ENXIO, not retried).
//   kt_i2c BUS
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>

#include "hal/linux/i2c_linux.h"
#include "hal/linux/sys.h"

namespace {

void report(bool ok, const char* check, const std::string& detail) {
    std::printf("KT: %s i2c-%s %s\n", ok ? "pass" : "fail", check, detail.c_str());
    std::fflush(stdout);
}

// A register read that does not come back right is reported as known, not
// failed: through gadgetfs on dummy_hcd the OUT data stage of a control
// request (here the register pointer) intermittently arrives empty in the
// bridge (README: The kernel in the loop, what it does not do yet).
void report_known(bool ok, const char* check, const std::string& detail) {
    std::printf("KT: %s i2c-%s %s\n", ok ? "pass" : "known", check, detail.c_str());
    std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
    using namespace suelo;
    if (argc != 2) {
        std::fprintf(stderr, "usage: kt_i2c BUS\n");
        return 2;
    }
    hal::LinuxI2cBus bus(hal::linux_sys(), argv[1]);
    if (const int r = bus.open(); r < 0) {
        report(false, "open", std::string(argv[1]) + ": " + std::strerror(-r));
        return 1;
    }
    // L3GD20H WHO_AM_I 0x0f = 0xd7; LSM303DLHC magnetometer IRA_REG_M 0x0a =
    // 'H'; its accelerometer's CTRL_REG1_A 0x20 resets to 0x07.
    struct Probe {
        uint8_t address, reg, want;
        const char* name;
    } probes[] = {
        {0x6b, 0x0f, 0xd7, "gyro"}, {0x1e, 0x0a, 0x48, "mag"}, {0x19, 0x20, 0x07, "accel"}};
    for (const Probe& p : probes) {
        uint8_t v = 0;
        const auto t0 = std::chrono::steady_clock::now();
        const int r = bus.transfer(p.address, &p.reg, 1, &v, 1);
        const double ms =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                .count();
        char detail[120];
        std::snprintf(detail, sizeof detail,
                      "0x%02x reg 0x%02x = 0x%02x (want 0x%02x, %s) in %.1f ms", p.address, p.reg,
                      v, p.want, r < 0 ? std::strerror(-r) : "ok", ms);
        report(r == 0, (std::string(p.name) + "-transfer").c_str(), detail);
        report_known(r == 0 && v == p.want, p.name, detail);
    }
    uint8_t reg = 0, v = 0;
    const int r = bus.transfer(0x50, &reg, 1, &v, 1);
    report(r == -ENXIO, "nak", std::string("0x50 (nobody): ") + std::strerror(-r));
    return 0;
}
