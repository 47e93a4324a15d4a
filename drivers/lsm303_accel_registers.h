// LSM303DLHC accelerometer (ST datasheet DocID018771), I2C 0x19: the
// registers and bit fields suelo uses, typed. It has no WHO_AM_I.
#pragma once

#include <cstdint>

namespace suelo::drivers::lsm303_accel {

constexpr uint8_t kAddress = 0x19;

enum class Register : uint8_t {
    kCtrlReg1 = 0x20,
    kCtrlReg4 = 0x23,
    kCtrlReg5 = 0x24,
    kStatusReg = 0x27,
    kOutXL = 0x28,  // X, Y, Z, little endian, left-justified 12 bit, 0x28..0x2d
};

// CTRL_REG1_A: ODR[7:4] LPen[3] Zen Yen Xen; 0x57 = 100 Hz, all axes (thesis).
constexpr uint8_t kCtrlReg1Odr = 0xf << 4;
constexpr int kCtrlReg1OdrShift = 4;
constexpr uint8_t kCtrlReg1OdrMaxValid = 9;  // 1010..1111 are not data rates (Table 20)
constexpr uint8_t kCtrlReg1LowPower = 1u << 3;
constexpr uint8_t kCtrlReg1AllAxes = 0x07;
constexpr uint8_t kCtrlReg1Odr100Hz = 0x5 << 4;
constexpr uint8_t kCtrlReg1_100HzAllAxes = kCtrlReg1Odr100Hz | kCtrlReg1AllAxes;
// CTRL_REG4_A: BDU[7] BLE[6] FS[5:4] HR[3]; 0x08 = high resolution, +/-2 g (thesis).
constexpr uint8_t kCtrlReg4Bdu = 1u << 7;
constexpr uint8_t kCtrlReg4Ble = 1u << 6;  // big endian
constexpr uint8_t kCtrlReg4Fs = 0x3 << 4;  // 00: +/-2 g
constexpr uint8_t kCtrlReg4HighRes = 1u << 3;
constexpr uint8_t kCtrlReg5Boot = 1u << 7;
constexpr uint8_t kStatusZyxda = 1u << 3;
// +/-2 g, high resolution: 1 mg per LSB of the 12-bit value (datasheet Table 3).
constexpr double kGPerLsb = 0.001;

}  // namespace suelo::drivers::lsm303_accel
