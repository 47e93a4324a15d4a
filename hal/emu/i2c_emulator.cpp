#include "hal/emu/i2c_emulator.h"

#include <cerrno>

namespace suelo::hal {

int RegisterFileDevice::handle(const uint8_t* tx, size_t tx_len, uint8_t* rx, size_t rx_len) {
    if (tx_len > 0) {
        increment_ = always_increment_ || (tx[0] & RegisterFileDevice::kAutoIncrement) != 0;
        pointer_ = static_cast<uint8_t>(tx[0] & 0x7f);
        for (size_t i = 1; i < tx_len; ++i) {
            if (fail_[pointer_]) return fail_[pointer_];
            if (!read_only_[pointer_]) regs_[pointer_] = tx[i];
            ++writes_;
            on_write(pointer_, tx[i]);
            if (increment_) advance();
        }
    }
    for (size_t i = 0; i < rx_len; ++i) {
        if (fail_[pointer_]) return fail_[pointer_];
        on_read(pointer_);
        rx[i] = regs_[pointer_];
        if (increment_) advance();
    }
    return 0;
}

int I2cEmulator::transfer(uint8_t address, const uint8_t* tx, size_t tx_len, uint8_t* rx,
                          size_t rx_len) {
    ++stats_.transfers;
    if ((tx_len == 0 && rx_len == 0) || address > 0x7f) {
        ++stats_.errors;
        return -EINVAL;
    }
    if (fail_count_ > 0) {
        --fail_count_;
        ++stats_.errors;
        return fail_err_;
    }
    auto it = devices_.find(address);
    if (it == devices_.end()) {
        ++stats_.errors;
        return -ENXIO;  // nobody acknowledged the address
    }
    const int r = it->second->handle(tx, tx_len, rx, rx_len);
    if (r < 0) ++stats_.errors;
    return r;
}

}  // namespace suelo::hal
