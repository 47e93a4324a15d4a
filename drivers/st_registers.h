// Register maps of the IMU chips (from the ST datasheets), typed.
//   L3GD20H  three-axis gyro            I2C 0x6B (SA0 high) / 0x6A
//   LSM303DLHC accelerometer            I2C 0x19
//   LSM303DLHC magnetometer             I2C 0x1E
#pragma once

#include <cstdint>

namespace suelo::drivers {

namespace l3gd20h {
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
constexpr uint8_t kCtrl1PowerOn = 1u << 3;
constexpr uint8_t kCtrl1AllAxes = 0x07;
// CTRL4: BDU[7] BLE[6] FS[5:4] ...; FS = 10 -> 2000 dps (thesis: CTRL4 = 0x20)
constexpr uint8_t kCtrl4Bdu = 1u << 7;
constexpr uint8_t kCtrl4Fs2000 = 0x20;
// CTRL5: BOOT[7] reboots the memory content (all registers to defaults).
constexpr uint8_t kCtrl5Boot = 1u << 7;
constexpr uint8_t kStatusZyxda = 1u << 3;
constexpr uint8_t kStatusZyxor = 1u << 7;
// 2000 dps full scale: 70 mdps per LSB (datasheet Table 4).
constexpr double kDpsPerLsb = 0.070;
}  // namespace l3gd20h

namespace lsm303_accel {
constexpr uint8_t kAddress = 0x19;

enum class Register : uint8_t {
    kCtrlReg1 = 0x20,
    kCtrlReg4 = 0x23,
    kCtrlReg5 = 0x24,
    kStatusReg = 0x27,
    kOutXL = 0x28,  // X, Y, Z, little endian, left-justified 12 bit, 0x28..0x2d
};

// CTRL_REG1_A: ODR[7:4] LPen[3] Zen Yen Xen; 0x57 = 100 Hz, all axes (thesis).
constexpr uint8_t kCtrlReg1_100HzAllAxes = 0x57;
// CTRL_REG4_A: BDU[7] BLE[6] FS[5:4] HR[3]; 0x08 = high resolution, +/-2 g (thesis).
constexpr uint8_t kCtrlReg4Bdu = 1u << 7;
constexpr uint8_t kCtrlReg4HighRes = 0x08;
constexpr uint8_t kCtrlReg5Boot = 1u << 7;
constexpr uint8_t kStatusZyxda = 1u << 3;
// +/-2 g, high resolution: 1 mg per LSB of the 12-bit value (datasheet Table 3).
constexpr double kGPerLsb = 0.001;
}  // namespace lsm303_accel

namespace lsm303_mag {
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

// CRA_REG_M: DO[4:2]; 0x14 = 30 Hz (thesis).
constexpr uint8_t kCra30Hz = 0x14;
// CRB_REG_M: GN[7:5]; 001 = +/-1.3 gauss.
constexpr uint8_t kCrbGain1_3 = 0x20;
// MR_REG_M: MD[1:0] = 00 continuous conversion (thesis).
constexpr uint8_t kMrContinuous = 0x00;
constexpr uint8_t kSrDrdy = 1u << 0;
// Gain 1.3 gauss: X/Y 1100 LSB/gauss, Z 980 LSB/gauss (datasheet Table 75).
constexpr double kLsbPerGaussXY = 1100.0;
constexpr double kLsbPerGaussZ = 980.0;
}  // namespace lsm303_mag

}  // namespace suelo::drivers
