// The I2C stack: the register-file chip emulator, and the Linux i2c-dev
// backend running unmodified against an emulated /dev/i2c-1.
#include <linux/i2c.h>

#include <cerrno>
#include <memory>

#include "hal/emu/i2c_emulator.h"
#include "hal/fake/fake_sys.h"
#include "hal/linux/i2c_linux.h"
#include "tests/support/cmocka.h"

using namespace suelo::hal;

static void test_register_file_auto_increment(void**) {
    I2cEmulator bus;
    RegisterFileDevice chip;
    for (int r = 0x28; r < 0x2e; ++r)
        chip.set_reg(static_cast<uint8_t>(r), static_cast<uint8_t>(r * 3));
    bus.attach(0x6b, chip);
    uint8_t out[6] = {};
    // With bit 7 the pointer steps through six output registers...
    assert_int_equal(
        i2c_read_registers(bus, 0x6b, 0x28 | RegisterFileDevice::kAutoIncrement, out, 6), 0);
    for (int i = 0; i < 6; ++i)
        assert_int_equal(out[i], (0x28 + i) * 3);
    // ...without it an ST chip re-reads the same register.
    assert_int_equal(i2c_read_registers(bus, 0x6b, 0x28, out, 3), 0);
    for (int i = 0; i < 3; ++i)
        assert_int_equal(out[i], 0x28 * 3);
    assert_int_equal(i2c_write_register(bus, 0x6b, 0x23, 0x20), 0);
    assert_int_equal(chip.reg(0x23), 0x20);
    chip.set_read_only(0x0f);
    chip.set_reg(0x0f, 0xd7);
    assert_int_equal(i2c_write_register(bus, 0x6b, 0x0f, 0x00), 0);
    assert_int_equal(chip.reg(0x0f), 0xd7);
}

static void test_fake_bus_faults(void**) {
    I2cEmulator bus;
    RegisterFileDevice chip;
    bus.attach(0x19, chip);
    uint8_t v = 0;
    assert_int_equal(i2c_read_registers(bus, 0x1e, 0x00, &v, 1), -ENXIO);  // nobody there
    chip.fail_register(0x27, -EREMOTEIO);
    assert_int_equal(i2c_read_registers(bus, 0x19, 0x27, &v, 1), -EREMOTEIO);
    assert_int_equal(i2c_read_registers(bus, 0x19, 0x20, &v, 1), 0);
    bus.fail_next(2, -ETIMEDOUT);
    assert_int_equal(i2c_read_registers(bus, 0x19, 0x20, &v, 1), -ETIMEDOUT);
    assert_int_equal(i2c_read_registers(bus, 0x19, 0x20, &v, 1), -ETIMEDOUT);
    assert_int_equal(i2c_read_registers(bus, 0x19, 0x20, &v, 1), 0);
    assert_int_equal(bus.stats().transfers, 6);
    assert_int_equal(bus.stats().errors, 4);
}

struct Rig {
    FakeSys sys;
    I2cEmulator chips;
    RegisterFileDevice gyro;
    std::shared_ptr<FakeI2cDevNode> node = std::make_shared<FakeI2cDevNode>(chips);
    Rig() {
        gyro.set_reg(0x0f, 0xd7);
        chips.attach(0x6b, gyro);
        sys.add("/dev/i2c-1", node);
    }
};

static void test_linux_bus_reads_through_i2c_rdwr(void**) {
    Rig rig;
    LinuxI2cBus bus(rig.sys, "/dev/i2c-1");
    assert_int_equal(bus.open(), 0);
    uint8_t who = 0;
    assert_int_equal(i2c_read_registers(bus, 0x6b, 0x0f, &who, 1), 0);
    assert_int_equal(who, 0xd7);
    assert_int_equal(i2c_write_register(bus, 0x6b, 0x20, 0x0f), 0);
    assert_int_equal(rig.gyro.reg(0x20), 0x0f);
    assert_int_equal(rig.node->rdwr_calls(), 2);
    assert_int_equal(bus.stats().transfers, 2);
    assert_int_equal(bus.stats().errors, 0);
}

static void test_linux_bus_retries_transient_errors_a_bounded_number_of_times(void**) {
    Rig rig;
    LinuxI2cBus bus(rig.sys, "/dev/i2c-1");
    assert_int_equal(bus.open(), 0);
    uint8_t who = 0;
    rig.node->fail_next(2, -EIO);  // two glitches, then success
    assert_int_equal(i2c_read_registers(bus, 0x6b, 0x0f, &who, 1), 0);
    assert_int_equal(who, 0xd7);
    assert_int_equal(bus.stats().retries, 2);
    assert_int_equal(bus.stats().errors, 0);
    rig.node->fail_next(10, -ETIMEDOUT);  // persistent: gives up after kMaxAttempts
    assert_int_equal(i2c_read_registers(bus, 0x6b, 0x0f, &who, 1), -ETIMEDOUT);
    assert_int_equal(rig.node->rdwr_calls(), 3 + LinuxI2cBus::kMaxAttempts);
    assert_int_equal(bus.stats().errors, 1);
}

// EINTR (a signal arrived) used to fail the transfer at once, as if the chip
// had NACKed. Now it is retried without using up the attempts for real errors.
static void test_linux_bus_retries_eintr_without_using_attempts(void**) {
    Rig rig;
    LinuxI2cBus bus(rig.sys, "/dev/i2c-1");
    assert_int_equal(bus.open(), 0);
    uint8_t who = 0;
    rig.node->fail_sequence({-EINTR, -EIO, -EINTR, -EINTR, -EIO});  // then success
    assert_int_equal(i2c_read_registers(bus, 0x6b, 0x0f, &who, 1), 0);
    assert_int_equal(who, 0xd7);
    assert_int_equal(rig.node->rdwr_calls(), 6);
    assert_int_equal(bus.stats().interrupted, 3);
    assert_int_equal(bus.stats().retries, 2);
    assert_int_equal(bus.stats().errors, 0);
    // A storm of signals is bounded: the transfer fails, counted.
    rig.node->fail_sequence(std::vector<int>(100, -EINTR));
    assert_int_equal(i2c_read_registers(bus, 0x6b, 0x0f, &who, 1), -EINTR);
    assert_int_equal(rig.node->rdwr_calls(), 6 + 1 + LinuxI2cBus::kMaxInterrupts);
    assert_int_equal(bus.stats().interrupted, 3 + LinuxI2cBus::kMaxInterrupts);
    assert_int_equal(bus.stats().errors, 1);
}

static void test_linux_bus_does_not_retry_a_nack(void**) {
    Rig rig;
    LinuxI2cBus bus(rig.sys, "/dev/i2c-1");
    assert_int_equal(bus.open(), 0);
    uint8_t v = 0;
    assert_int_equal(i2c_read_registers(bus, 0x1e, 0x00, &v, 1), -EREMOTEIO);
    assert_int_equal(rig.node->rdwr_calls(), 1);
    assert_int_equal(bus.stats().retries, 0);
    assert_int_equal(bus.stats().errors, 1);
}

static void test_linux_bus_open_errors(void**) {
    Rig rig;
    LinuxI2cBus missing(rig.sys, "/dev/i2c-7");
    assert_int_equal(missing.open(), -ENOENT);
    uint8_t v;
    assert_int_equal(i2c_read_registers(missing, 0x6b, 0x0f, &v, 1), -EBADF);
    rig.sys.fail_open("/dev/i2c-1", -EACCES);
    LinuxI2cBus denied(rig.sys, "/dev/i2c-1");
    assert_int_equal(denied.open(), -EACCES);
    rig.sys.fail_open("/dev/i2c-1", 0);
    rig.node->set_funcs(I2C_FUNC_SMBUS_BYTE);  // an SMBus-only adapter
    LinuxI2cBus smbus(rig.sys, "/dev/i2c-1");
    assert_int_equal(smbus.open(), -EOPNOTSUPP);
    assert_int_equal(rig.sys.open_fds(), 0);  // nothing leaked on the error paths
}

static void test_linux_bus_rejects_bad_arguments(void**) {
    Rig rig;
    LinuxI2cBus bus(rig.sys, "/dev/i2c-1");
    assert_int_equal(bus.open(), 0);
    uint8_t big[LinuxI2cBus::kMaxTransfer + 1] = {};
    assert_int_equal(bus.transfer(0x6b, nullptr, 0, nullptr, 0), -EINVAL);
    assert_int_equal(bus.transfer(0x80, big, 1, nullptr, 0), -EINVAL);
    assert_int_equal(bus.transfer(0x6b, big, 1, big, sizeof big), -EINVAL);
    assert_int_equal(rig.node->rdwr_calls(), 0);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_register_file_auto_increment),
        cmocka_unit_test(test_fake_bus_faults),
        cmocka_unit_test(test_linux_bus_reads_through_i2c_rdwr),
        cmocka_unit_test(test_linux_bus_retries_transient_errors_a_bounded_number_of_times),
        cmocka_unit_test(test_linux_bus_retries_eintr_without_using_attempts),
        cmocka_unit_test(test_linux_bus_does_not_retry_a_nack),
        cmocka_unit_test(test_linux_bus_open_errors),
        cmocka_unit_test(test_linux_bus_rejects_bad_arguments),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
