#include "drivers/imu_chips.h"

#include <cerrno>
#include <cmath>

namespace suelo::drivers {
namespace {

constexpr double kG = 9.80665;
constexpr double kDegToRad = M_PI / 180.0;

int16_t le16(const uint8_t* p) {
    return static_cast<int16_t>(p[0] | (p[1] << 8));
}
int16_t be16(const uint8_t* p) {
    return static_cast<int16_t>((p[0] << 8) | p[1]);
}
uint8_t r(l3gd20h::Register x) {
    return static_cast<uint8_t>(x);
}
uint8_t r(lsm303_accel::Register x) {
    return static_cast<uint8_t>(x);
}
uint8_t r(lsm303_mag::Register x) {
    return static_cast<uint8_t>(x);
}

// Configuration tables (thesis Sec. 5.3 values, plus block data update so a
// burst read never mixes two samples).
const RegisterSetting kGyroInit[] = {
    // 100 Hz (DR = 00 with LOW_ODR = 0), normal mode, all axes.
    {r(l3gd20h::Register::kLowOdr), 0x00, l3gd20h::kLowOdrEnable},
    {r(l3gd20h::Register::kCtrl1), l3gd20h::kCtrl1PowerOn | l3gd20h::kCtrl1AllAxes,
     l3gd20h::kCtrl1Dr | l3gd20h::kCtrl1Bw},
    {r(l3gd20h::Register::kCtrl4), l3gd20h::kCtrl4Bdu | l3gd20h::kCtrl4Fs2000,
     l3gd20h::kCtrl4Ble | (l3gd20h::kCtrl4Fs & ~l3gd20h::kCtrl4Fs2000)},
};
const RegisterSetting kAccelInit[] = {
    {r(lsm303_accel::Register::kCtrlReg1), lsm303_accel::kCtrlReg1_100HzAllAxes,
     (lsm303_accel::kCtrlReg1Odr & ~lsm303_accel::kCtrlReg1Odr100Hz) |
         lsm303_accel::kCtrlReg1LowPower},
    {r(lsm303_accel::Register::kCtrlReg4),
     lsm303_accel::kCtrlReg4Bdu | lsm303_accel::kCtrlReg4HighRes,
     lsm303_accel::kCtrlReg4Ble | lsm303_accel::kCtrlReg4Fs},
};
const RegisterSetting kMagInit[] = {
    {r(lsm303_mag::Register::kCraRegM), lsm303_mag::kCra30Hz,
     lsm303_mag::kCraTempEnable | (lsm303_mag::kCraDo & ~lsm303_mag::kCraDo30Hz) |
         lsm303_mag::kCraReserved},
    {r(lsm303_mag::Register::kCrbRegM), lsm303_mag::kCrbGain1_3,
     (lsm303_mag::kCrbGain & ~lsm303_mag::kCrbGain1_3) | lsm303_mag::kCrbReserved},
    {r(lsm303_mag::Register::kMrRegM), lsm303_mag::kMrContinuous, lsm303_mag::kMrMode},
};

constexpr hal::TimeNs kGyroPeriod = 10 * hal::kNsPerMs;
constexpr hal::TimeNs kAccelPeriod = 10 * hal::kNsPerMs;
constexpr hal::TimeNs kMagPeriod = 33 * hal::kNsPerMs;

}  // namespace

void convert_gyro(const uint8_t raw[6], double out[3]) {
    for (int i = 0; i < 3; ++i)
        out[i] = le16(raw + 2 * i) * l3gd20h::kDpsPerLsb * kDegToRad;
}

void convert_accel(const uint8_t raw[6], double out[3]) {
    // 12 bits, left-justified in 16: shift keeps the sign.
    for (int i = 0; i < 3; ++i)
        out[i] = (le16(raw + 2 * i) >> 4) * lsm303_accel::kGPerLsb * kG;
}

void convert_mag(const uint8_t raw[6], double out[3]) {
    out[0] = be16(raw + 0) / lsm303_mag::kLsbPerGaussXY;
    out[2] = be16(raw + 2) / lsm303_mag::kLsbPerGaussZ;  // the chip sends X, Z, Y
    out[1] = be16(raw + 4) / lsm303_mag::kLsbPerGaussXY;
}

// --- L3GD20H ---------------------------------------------------------------

L3gd20h::L3gd20h(hal::I2cBus& bus, hal::Clock& clock, uint8_t address)
    : StSensor(bus, clock, address, kGyroInit, sizeof kGyroInit / sizeof kGyroInit[0], kGyroPeriod,
               true) {}

int L3gd20h::check_identity() {
    const int res = read_regs(r(l3gd20h::Register::kWhoAmI), &who_am_i_, 1);
    if (res < 0) return res;
    return (who_am_i_ == l3gd20h::kWhoAmIValue || who_am_i_ == l3gd20h::kWhoAmIL3gd20) ? 0
                                                                                       : -ENODEV;
}

int L3gd20h::request_reset() {
    return write_reg(r(l3gd20h::Register::kCtrl5), l3gd20h::kCtrl5Boot);
}

int L3gd20h::read_raw(uint8_t* raw) {
    return read_status_burst(r(l3gd20h::Register::kStatus), l3gd20h::kStatusZyxda, raw);
}

// --- LSM303DLHC accelerometer -----------------------------------------------

Lsm303Accel::Lsm303Accel(hal::I2cBus& bus, hal::Clock& clock, uint8_t address)
    : StSensor(bus, clock, address, kAccelInit, sizeof kAccelInit / sizeof kAccelInit[0],
               kAccelPeriod, true) {}

int Lsm303Accel::check_identity() {
    // The accelerometer has no WHO_AM_I. CTRL_REG1_A holds a data rate: its
    // power-on default (0x07), ours (0x57) or another one; a device that
    // reads back a rate the chip does not have (0xff: nothing drives the
    // bus) is not this chip.
    uint8_t v = 0;
    const int res = read_regs(r(lsm303_accel::Register::kCtrlReg1), &v, 1);
    if (res < 0) return res;
    const int odr = (v & lsm303_accel::kCtrlReg1Odr) >> lsm303_accel::kCtrlReg1OdrShift;
    return odr <= lsm303_accel::kCtrlReg1OdrMaxValid ? 0 : -ENODEV;
}

int Lsm303Accel::request_reset() {
    return write_reg(r(lsm303_accel::Register::kCtrlReg5), lsm303_accel::kCtrlReg5Boot);
}

int Lsm303Accel::read_raw(uint8_t* raw) {
    return read_status_burst(r(lsm303_accel::Register::kStatusReg), lsm303_accel::kStatusZyxda,
                             raw);
}

// --- LSM303DLHC magnetometer -----------------------------------------------

Lsm303Mag::Lsm303Mag(hal::I2cBus& bus, hal::Clock& clock, uint8_t address)
    : StSensor(bus, clock, address, kMagInit, sizeof kMagInit / sizeof kMagInit[0], kMagPeriod,
               false) {}

int Lsm303Mag::check_identity() {
    uint8_t id[3];
    const int res = read_regs(r(lsm303_mag::Register::kIraRegM), id, 3);
    if (res < 0) return res;
    for (int i = 0; i < 3; ++i)
        if (id[i] != lsm303_mag::kIdentity[i]) return -ENODEV;
    return 0;
}

int Lsm303Mag::request_reset() {
    // No reboot bit: put it to sleep; CONFIGURE sets it up from scratch.
    return write_reg(r(lsm303_mag::Register::kMrRegM), lsm303_mag::kMrSleep);
}

int Lsm303Mag::read_raw(uint8_t* raw) {
    uint8_t sr = 0;
    int res = read_regs(r(lsm303_mag::Register::kSrRegM), &sr, 1);
    if (res < 0) return res;
    if ((sr & lsm303_mag::kSrDrdy) == 0) return 0;
    res = read_regs(r(lsm303_mag::Register::kOutXHM), raw, 6);
    return res < 0 ? res : 1;
}

}  // namespace suelo::drivers
