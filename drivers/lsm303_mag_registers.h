// LSM303DLHC magnetometer (ST datasheet DocID018771), I2C 0x1E: the
// registers and bit fields suelo uses, typed.
#pragma once

#include <cstdint>

namespace suelo::drivers::lsm303_mag {

constexpr uint8_t kAddress = 0x1e;
// IRA/IRB/IRC_REG_M read 'H', '4', '3'.
constexpr uint8_t kIdentity[3] = {0x48, 0x34, 0x33};

enum class Register : uint8_t {
    kCraRegM = 0x00,
    kCrbRegM = 0x01,
    kMrRegM = 0x02,
    kOutXHM = 0x03,  // X, Z, Y (this order), big endian, 0x03..0x08
    kSrRegM = 0x09,
    kIraRegM = 0x0a,
};

// CRA_REG_M: TEMP_EN[7] DO[4:2]; 0x14 = 30 Hz (thesis).
constexpr uint8_t kCraTempEnable = 1u << 7;
constexpr uint8_t kCraDo = 0x7 << 2;
constexpr uint8_t kCraDo30Hz = 0x5 << 2;
constexpr uint8_t kCra30Hz = kCraDo30Hz;
constexpr uint8_t kCraReserved = 0x03;  // must read 0
// CRB_REG_M: GN[7:5]; 001 = +/-1.3 gauss.
constexpr uint8_t kCrbGain = 0x7 << 5;
constexpr uint8_t kCrbGain1_3 = 0x1 << 5;
constexpr uint8_t kCrbReserved = 0x1f;  // must read 0
// MR_REG_M: MD[1:0]: 00 continuous conversion (thesis), 11 sleep.
constexpr uint8_t kMrMode = 0x3;
constexpr uint8_t kMrContinuous = 0x00;
constexpr uint8_t kMrSleep = 0x03;
constexpr uint8_t kSrDrdy = 1u << 0;
// Gain 1.3 gauss: X/Y 1100 LSB/gauss, Z 980 LSB/gauss (datasheet Table 75).
constexpr double kLsbPerGaussXY = 1100.0;
constexpr double kLsbPerGaussZ = 980.0;

}  // namespace suelo::drivers::lsm303_mag
