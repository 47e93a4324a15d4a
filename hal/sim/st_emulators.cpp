#include "hal/sim/st_emulators.h"

#include <cmath>

namespace suelo::sim {
namespace {

void put_le(hal::RegisterFileDevice& d, uint8_t reg, int v) {
    d.set_reg(reg, static_cast<uint8_t>(v & 0xff));
    d.set_reg(static_cast<uint8_t>(reg + 1), static_cast<uint8_t>((v >> 8) & 0xff));
}
void put_be(hal::RegisterFileDevice& d, uint8_t reg, int v) {
    d.set_reg(reg, static_cast<uint8_t>((v >> 8) & 0xff));
    d.set_reg(static_cast<uint8_t>(reg + 1), static_cast<uint8_t>(v & 0xff));
}

}  // namespace

void L3gd20hEmulator::defaults() {
    for (int r = 0; r < 128; ++r)
        set_reg(static_cast<uint8_t>(r), 0);
    set_reg(0x0f, 0xd7);
    set_read_only(0x0f);
    set_reg(0x20, 0x07);  // CTRL1 power-on default: axes on, powered down
}

void L3gd20hEmulator::on_write(uint8_t reg, uint8_t value) {
    StChipEmulator::on_write(reg, value);
    if (reg == 0x24 && (value & 0x80)) defaults();  // BOOT
}

void L3gd20hEmulator::sample(double x, double y, double z) {
    if (stuck || (reg(0x20) & 0x08) == 0) return;  // powered down: nothing new
    put_le(*this, 0x28, static_cast<int>(std::lround(x / 0.070)));
    put_le(*this, 0x2a, static_cast<int>(std::lround(y / 0.070)));
    put_le(*this, 0x2c, static_cast<int>(std::lround(z / 0.070)));
    set_reg(0x27, static_cast<uint8_t>(reg(0x27) | 0x08));
}

void L3gd20hEmulator::on_read(uint8_t reg_read) {
    if (reg_read == 0x2d) set_reg(0x27, static_cast<uint8_t>(reg(0x27) & ~0x08));
}

void Lsm303AccelEmulator::defaults() {
    for (int r = 0; r < 128; ++r)
        set_reg(static_cast<uint8_t>(r), 0);
    set_reg(0x20, 0x07);
}

void Lsm303AccelEmulator::on_write(uint8_t reg, uint8_t value) {
    StChipEmulator::on_write(reg, value);
    if (reg == 0x24 && (value & 0x80)) defaults();
}

void Lsm303AccelEmulator::sample(double x, double y, double z) {
    if (stuck || (reg(0x20) & 0xf0) == 0) return;
    // 12-bit value, 1 mg per LSB, left-justified.
    put_le(*this, 0x28, static_cast<int>(std::lround(x * 1000)) * 16);
    put_le(*this, 0x2a, static_cast<int>(std::lround(y * 1000)) * 16);
    put_le(*this, 0x2c, static_cast<int>(std::lround(z * 1000)) * 16);
    set_reg(0x27, static_cast<uint8_t>(reg(0x27) | 0x08));
}

void Lsm303AccelEmulator::on_read(uint8_t reg_read) {
    if (reg_read == 0x2d) set_reg(0x27, static_cast<uint8_t>(reg(0x27) & ~0x08));
}

void Lsm303MagEmulator::defaults() {
    for (int r = 0; r < 128; ++r)
        set_reg(static_cast<uint8_t>(r), 0);
    set_reg(0x00, 0x10);
    set_reg(0x01, 0x20);
    set_reg(0x02, 0x03);  // sleep
    set_reg(0x0a, 0x48);
    set_reg(0x0b, 0x34);
    set_reg(0x0c, 0x33);
    for (uint8_t r : {0x0a, 0x0b, 0x0c})
        set_read_only(r);
}

void Lsm303MagEmulator::sample(double x, double y, double z) {
    if (stuck || (reg(0x02) & 0x03) != 0) return;
    put_be(*this, 0x03, static_cast<int>(std::lround(x * 1100)));
    put_be(*this, 0x05, static_cast<int>(std::lround(z * 980)));  // X, Z, Y
    put_be(*this, 0x07, static_cast<int>(std::lround(y * 1100)));
    set_reg(0x09, 0x01);
}

void Lsm303MagEmulator::on_read(uint8_t reg_read) {
    if (reg_read == 0x08) set_reg(0x09, 0x00);
}

}  // namespace suelo::sim
