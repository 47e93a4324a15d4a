#include "hal/i2c.h"

namespace suelo::hal {

int i2c_read_registers(I2cBus& bus, uint8_t address, uint8_t reg, uint8_t* out, size_t n) {
    return bus.transfer(address, &reg, 1, out, n);
}

int i2c_write_register(I2cBus& bus, uint8_t address, uint8_t reg, uint8_t value) {
    const uint8_t tx[2] = {reg, value};
    return bus.transfer(address, tx, sizeof tx, nullptr, 0);
}

}  // namespace suelo::hal
