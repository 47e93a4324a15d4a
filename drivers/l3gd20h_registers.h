// L3GD20H three-axis gyro (ST datasheet DocID023469), I2C 0x6B (SA0 high) /
// 0x6A: the registers and bit fields suelo uses, typed.
#pragma once

#include <cstdint>

namespace suelo::drivers::l3gd20h {

constexpr uint8_t kAddress = 0x6b;
constexpr uint8_t kWhoAmIValue = 0xd7;   // L3GD20H
constexpr uint8_t kWhoAmIL3gd20 = 0xd4;  // the older L3GD20, same map for our use

enum class Register : uint8_t {
    kWhoAmI = 0x0f,
    kCtrl1 = 0x20,
    kCtrl2 = 0x21,
    kCtrl3 = 0x22,
    kCtrl4 = 0x23,
    kCtrl5 = 0x24,
    kStatus = 0x27,
    kOutXL = 0x28,  // X, Y, Z, little endian, 0x28..0x2d
    kLowOdr = 0x39,
};

// CTRL1: DR[7:6] BW[5:4] PD[3] Zen[2] Yen[1] Xen[0]
constexpr uint8_t kCtrl1Dr = 0x3 << 6;  // output data rate
constexpr uint8_t kCtrl1Bw = 0x3 << 4;  // bandwidth
constexpr uint8_t kCtrl1PowerOn = 1u << 3;
constexpr uint8_t kCtrl1AllAxes = 0x07;
// CTRL4: BDU[7] BLE[6] FS[5:4] ...; FS = 10 -> 2000 dps (thesis: CTRL4 = 0x20)
constexpr uint8_t kCtrl4Bdu = 1u << 7;
constexpr uint8_t kCtrl4Ble = 1u << 6;  // big endian
constexpr uint8_t kCtrl4Fs = 0x3 << 4;
constexpr uint8_t kCtrl4Fs2000 = 0x2 << 4;
// CTRL5: BOOT[7] reboots the memory content (all registers to defaults).
constexpr uint8_t kCtrl5Boot = 1u << 7;
// LOW_ODR: Low_ODR[0] selects the low data rates.
constexpr uint8_t kLowOdrEnable = 1u << 0;
constexpr uint8_t kStatusZyxda = 1u << 3;
constexpr uint8_t kStatusZyxor = 1u << 7;
// 2000 dps full scale: 70 mdps per LSB (datasheet Table 4).
constexpr double kDpsPerLsb = 0.070;

}  // namespace suelo::drivers::l3gd20h
