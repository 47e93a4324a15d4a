// The IMU chip drivers against register-file emulators on the fake bus:
// conversions against datasheet figures, the init sequence byte for byte,
// NACKs, stuck data, a wrong chip, a chip that resets mid-run.
#include <cmath>
#include <tuple>
#include <utility>
#include <vector>

#include "base/ring.h"
#include "drivers/chip_imu_source.h"
#include "drivers/imu_chips.h"
#include "firmware/runtime/scheduler.h"
#include "hal/emu/i2c_emulator.h"
#include "hal/emu/manual_clock.h"
#include "hal/sim/st_emulators.h"
#include "tests/support/cmocka.h"

using namespace suelo;
using namespace suelo::drivers;
using hal::kNsPerMs;
using Writes = std::vector<std::pair<uint8_t, uint8_t>>;

namespace {

// Polls every 10 ms (the IMU loop) until a sample arrives or n polls pass.
template <typename Driver, typename Emu, typename Feed>
bool poll_until_sample(Driver& d, Emu& emu, hal::ManualClock& clock, Feed feed, Vec3Sample& out,
                       int n = 20) {
    for (int i = 0; i < n; ++i) {
        clock.advance(10 * kNsPerMs);
        feed(emu);
        if (d.poll(out) == 1) return true;
    }
    return false;
}

bool near(double a, double b, double tol) {
    return std::fabs(a - b) <= tol;
}

// The robot's three chips, emulated on one fake bus, and the IMU source.
struct ImuRig {
    hal::ManualClock clock;
    hal::I2cEmulator bus;
    sim::L3gd20hEmulator g_emu;
    sim::Lsm303AccelEmulator a_emu;
    sim::Lsm303MagEmulator m_emu;
    L3gd20h gyro{bus, clock};
    Lsm303Accel accel{bus, clock};
    Lsm303Mag mag{bus, clock};
    ChipImuSource imu{gyro, accel, mag, clock};
    ImuRig() {
        bus.attach(0x6b, g_emu);
        bus.attach(0x19, a_emu);
        bus.attach(0x1e, m_emu);
    }
    // References to every part, for structured bindings.
    auto parts() { return std::tie(clock, bus, g_emu, a_emu, m_emu, gyro, accel, mag, imu); }
};

}  // namespace

static void test_conversions_against_the_datasheets(void**) {
    double v[3];
    // L3GD20H, 2000 dps: 70 mdps/LSB. 1000 LSB = 70 dps; -1 LSB = -0.07 dps.
    const uint8_t g[6] = {0xe8, 0x03, 0xff, 0xff, 0x00, 0x80};
    convert_gyro(g, v);
    assert_true(near(v[0], 70.0 * M_PI / 180, 1e-12));
    assert_true(near(v[1], -0.07 * M_PI / 180, 1e-12));
    assert_true(near(v[2], -32768 * 0.07 * M_PI / 180, 1e-9));  // full scale, 2294 dps
    // LSM303DLHC accel, +/-2 g high resolution: 1 mg per 12-bit LSB, left-justified.
    const uint8_t a[6] = {0x80, 0x3e, 0x80, 0xc1, 0x00, 0x00};  // 16000 -> 1000 mg, -16000
    convert_accel(a, v);
    assert_true(near(v[0], 9.80665, 1e-9));
    assert_true(near(v[1], -9.80665, 1e-9));
    assert_true(v[2] == 0.0);
    // LSM303DLHC mag, gain 1.3: XY 1100, Z 980 LSB/gauss, sent as X, Z, Y big endian.
    const uint8_t m[6] = {0x04, 0x4c, 0x03, 0xd4, 0xfb, 0xb4};  // 1100, 980, -1100
    convert_mag(m, v);
    assert_true(near(v[0], 1.0, 1e-12));
    assert_true(near(v[1], -1.0, 1e-12));
    assert_true(near(v[2], 1.0, 1e-12));
}

static void test_gyro_init_sequence_and_samples(void**) {
    hal::ManualClock clock(5 * hal::kNsPerSec);
    hal::I2cEmulator bus;
    sim::L3gd20hEmulator emu;
    bus.attach(0x6b, emu);
    L3gd20h gyro(bus, clock);
    Vec3Sample s;
    auto feed = [](sim::L3gd20hEmulator& e) { e.sample(10.5, -3.5, 90.02); };
    assert_true(poll_until_sample(gyro, emu, clock, feed, s));
    // Reboot, then the table: LOW_ODR, CTRL1 = 0x0f (100 Hz, normal, all
    // axes), CTRL4 = 0xa0 (block data update, 2000 dps: the thesis's 0x20).
    const Writes expect = {{0x24, 0x80}, {0x39, 0x00}, {0x20, 0x0f}, {0x23, 0xa0}};
    assert_true(emu.writes == expect);
    assert_int_equal(gyro.who_am_i(), 0xd7);
    assert_true(gyro.health().healthy());
    assert_true(near(s.v[0], 10.5 * M_PI / 180, 0.035 * M_PI / 180));
    assert_true(near(s.v[1], -3.5 * M_PI / 180, 0.035 * M_PI / 180));
    assert_true(near(s.v[2], 90.02 * M_PI / 180, 0.035 * M_PI / 180));
    assert_int_equal(s.t, clock.now());  // stamped when read
    // No new data: no sample, no fault.
    clock.advance(10 * kNsPerMs);
    assert_int_equal(gyro.poll(s), 0);
    assert_int_equal(gyro.health().bus_errors, 0);
}

static void test_accel_and_mag_init_sequences(void**) {
    hal::ManualClock clock;
    hal::I2cEmulator bus;
    sim::Lsm303AccelEmulator acc_emu;
    sim::Lsm303MagEmulator mag_emu;
    bus.attach(0x19, acc_emu);
    bus.attach(0x1e, mag_emu);
    Lsm303Accel acc(bus, clock);
    Lsm303Mag mag(bus, clock);
    Vec3Sample s;
    assert_true(poll_until_sample(
        acc, acc_emu, clock, [](sim::Lsm303AccelEmulator& e) { e.sample(0.01, -0.02, 1.0); }, s));
    const Writes acc_expect = {{0x24, 0x80}, {0x20, 0x57}, {0x23, 0x88}};
    assert_true(acc_emu.writes == acc_expect);
    assert_true(near(s.v[2], 9.80665, 0.002 * 9.81));
    assert_true(near(s.v[1], -0.02 * 9.80665, 0.002 * 9.81));
    assert_true(poll_until_sample(
        mag, mag_emu, clock, [](sim::Lsm303MagEmulator& e) { e.sample(0.27, 0.05, -0.29); }, s));
    const Writes mag_expect = {{0x02, 0x03}, {0x00, 0x14}, {0x01, 0x20}, {0x02, 0x00}};
    assert_true(mag_emu.writes == mag_expect);
    assert_true(near(s.v[0], 0.27, 1e-3));
    assert_true(near(s.v[1], 0.05, 1e-3));
    assert_true(near(s.v[2], -0.29, 1.1e-3));
}

static void test_wrong_chip_is_refused_and_retried(void**) {
    hal::ManualClock clock;
    hal::I2cEmulator bus;
    sim::L3gd20hEmulator emu;
    emu.set_reg(0x0f, 0x33);  // something else answers at 0x6b
    bus.attach(0x6b, emu);
    L3gd20h gyro(bus, clock);
    Vec3Sample s;
    assert_int_equal(gyro.poll(s), 0);
    assert_int_equal(static_cast<int>(gyro.state()), static_cast<int>(SensorState::kFailed));
    assert_int_equal(gyro.health().identity_failures, 1);
    assert_true(emu.writes.empty());  // nothing was written to a chip we do not know
    // The old L3GD20 is accepted; the retry comes after the back-off.
    emu.set_reg(0x0f, 0xd4);
    clock.advance(500 * kNsPerMs);
    gyro.poll(s);
    assert_int_equal(gyro.health().identity_failures, 1);  // still waiting
    auto feed = [](sim::L3gd20hEmulator& e) { e.sample(1, 2, 3); };
    assert_true(poll_until_sample(gyro, emu, clock, feed, s, 100));
    assert_int_equal(gyro.who_am_i(), 0xd4);
}

// The accelerometer has no WHO_AM_I: a device that acknowledges but reads
// back a CTRL_REG1_A no LSM303DLHC can hold (0xff: no data rate) is refused,
// and nothing is written to it; the chip's power-on value is accepted.
static void test_accel_identity_is_checked(void**) {
    hal::ManualClock clock;
    hal::I2cEmulator bus;
    sim::Lsm303AccelEmulator emu;
    emu.set_reg(0x20, 0xff);
    bus.attach(0x19, emu);
    Lsm303Accel accel(bus, clock);
    Vec3Sample s;
    assert_int_equal(accel.poll(s), 0);
    assert_int_equal(static_cast<int>(accel.state()), static_cast<int>(SensorState::kFailed));
    assert_int_equal(accel.health().identity_failures, 1);
    assert_true(emu.writes.empty());  // nothing written to a chip we do not know
    emu.set_reg(0x20, 0x07);          // power-on default
    clock.advance(2 * kNsPerSec);
    auto feed = [](sim::Lsm303AccelEmulator& e) { e.sample(0.0, 0.0, 1.0); };
    assert_true(poll_until_sample(accel, emu, clock, feed, s, 100));
    assert_int_equal(accel.health().identity_failures, 1);
}

static void test_nacks_are_counted_and_reset_the_chip(void**) {
    hal::ManualClock clock;
    hal::I2cEmulator bus;
    sim::L3gd20hEmulator emu;
    bus.attach(0x6b, emu);
    L3gd20h gyro(bus, clock);
    Vec3Sample s;
    auto feed = [](sim::L3gd20hEmulator& e) { e.sample(0, 0, 5); };
    assert_true(poll_until_sample(gyro, emu, clock, feed, s));
    const uint64_t resets = gyro.health().resets;
    bus.detach(0x6b);  // the chip stops answering (loose cable)
    for (int i = 0; i < 5; ++i) {
        clock.advance(10 * kNsPerMs);
        assert_int_equal(gyro.poll(s), 0);
    }
    assert_int_equal(gyro.health().bus_errors, 5);
    assert_int_equal(static_cast<int>(gyro.state()), static_cast<int>(SensorState::kReset));
    bus.attach(0x6b, emu);  // back: reset, configure, read again
    assert_true(poll_until_sample(gyro, emu, clock, feed, s));
    assert_int_equal(gyro.health().resets, resets + 1);
    assert_true(gyro.health().healthy());
}

static void test_stuck_data_resets_the_chip(void**) {
    hal::ManualClock clock;
    hal::I2cEmulator bus;
    sim::L3gd20hEmulator emu;
    bus.attach(0x6b, emu);
    L3gd20h gyro(bus, clock);
    Vec3Sample s;
    auto feed = [](sim::L3gd20hEmulator& e) { e.sample(0, 0, 1); };
    assert_true(poll_until_sample(gyro, emu, clock, feed, s));
    emu.stuck = true;
    for (int i = 0; i < 12; ++i) {
        clock.advance(10 * kNsPerMs);
        gyro.poll(s);
    }
    assert_int_equal(gyro.health().stuck, 1);
    emu.stuck = false;
    assert_true(poll_until_sample(gyro, emu, clock, feed, s));
}

static void test_brown_out_is_noticed_and_reconfigured(void**) {
    hal::ManualClock clock;
    hal::I2cEmulator bus;
    sim::L3gd20hEmulator emu;
    bus.attach(0x6b, emu);
    L3gd20h gyro(bus, clock);
    Vec3Sample s;
    auto feed = [](sim::L3gd20hEmulator& e) { e.sample(0, 0, 45); };
    assert_true(poll_until_sample(gyro, emu, clock, feed, s));
    emu.brown_out();  // registers back to power-on defaults (CTRL4: 245 dps, no BDU)
    emu.writes.clear();
    int samples = 0;
    for (int i = 0; i < 20; ++i) {
        clock.advance(10 * kNsPerMs);
        feed(emu);
        samples += gyro.poll(s);
    }
    assert_int_equal(gyro.health().config_mismatches, 1);
    assert_true(samples > 10);
    assert_true(near(s.v[2], 45 * M_PI / 180, 0.035 * M_PI / 180));
    // Configured again (no reboot needed): the table rewritten.
    assert_int_equal(emu.reg(0x23), 0xa0);
    assert_int_equal(emu.reg(0x20), 0x0f);
}

static void test_register_that_does_not_stick_fails_configuration(void**) {
    hal::ManualClock clock;
    hal::I2cEmulator bus;
    sim::L3gd20hEmulator emu;
    emu.set_read_only(0x23);  // CTRL4 ignores writes
    bus.attach(0x6b, emu);
    L3gd20h gyro(bus, clock);
    Vec3Sample s;
    for (int i = 0; i < 30; ++i) {
        clock.advance(10 * kNsPerMs);
        gyro.poll(s);
    }
    assert_int_equal(static_cast<int>(gyro.state()), static_cast<int>(SensorState::kFailed));
    assert_int_equal(gyro.health().configure_failures, 3);
    assert_int_equal(gyro.health().samples, 0);
}

static void test_imu_source_degrades_without_accel(void**) {
    ImuRig rig;
    auto [clock, bus, g_emu, a_emu, m_emu, gyro, accel, mag, imu] = rig.parts();
    int samples = 0, with_accel = 0, mags = 0;
    hal::ImuSample s;
    hal::MagSample ms;
    for (int i = 0; i < 60; ++i) {
        clock.advance(10 * kNsPerMs);
        g_emu.sample(0, 0, 30);
        if (i < 30) a_emu.sample(0, 0, 1);
        if (i % 3 == 0) m_emu.sample(0.2, 0, -0.3);
        if (i == 30) bus.detach(0x19);  // the accelerometer dies
        if (imu.poll(s) == 1) {
            ++samples;
            with_accel += s.accel_valid;
            assert_true(near(s.gyro[2], 30 * M_PI / 180, 0.04 * M_PI / 180));
            if (s.accel_valid) assert_true(near(s.accel[2], 9.80665, 0.02));
        }
        mags += imu.take_mag(ms);
    }
    // The gyro paces the samples the whole time; accel marks itself invalid.
    assert_true(samples >= 55);
    assert_true(with_accel >= 20 && with_accel <= 32);
    assert_true(mags >= 15);
    assert_false(accel.health().healthy());
    assert_true(gyro.health().healthy());
}

static void test_imu_loop_on_the_scheduler(void**) {
    // The firmware's IMU loop: 100 Hz on the scheduler (fake clock, inline),
    // the chips on the fake bus, samples into an SPSC ring for the consumers.
    ImuRig rig;
    auto [clock, bus, g_emu, a_emu, m_emu, gyro, accel, mag, imu] = rig.parts();
    SpscRing<hal::ImuSample, 256> ring;
    struct ImuLoop : LoopTask {
        ImuLoop(sim::L3gd20hEmulator& g, sim::Lsm303AccelEmulator& a, ChipImuSource& s,
                SpscRing<hal::ImuSample, 256>& r)
            : g_(g), a_(a), src(s), ring(r) {}
        bool run(hal::TimeNs) override {
            g_.sample(0, 0, 12);  // the chips produce at their own 100 Hz
            a_.sample(0, 0, 1);
            hal::ImuSample s;
            while (src.poll(s) > 0)
                ring.push(s);
            return true;
        }
        sim::L3gd20hEmulator& g_;
        sim::Lsm303AccelEmulator& a_;
        ChipImuSource& src;
        SpscRing<hal::ImuSample, 256>& ring;
    } task(g_emu, a_emu, imu, ring);
    Scheduler sched(clock);
    LoopSpec spec;
    spec.name = "imu";
    spec.period = 10 * kNsPerMs;
    sched.add(spec, task);
    sched.run_until(1000 * kNsPerMs);
    bus.detach(0x19);  // the accelerometer fails half way
    sched.run_until(2000 * kNsPerMs);
    int n = 0, with_accel = 0;
    hal::ImuSample s;
    hal::TimeNs last = 0;
    bool ordered = true;
    while (ring.pop(s)) {
        ++n;
        with_accel += s.accel_valid;
        ordered &= s.t > last;
        last = s.t;
    }
    // 200 loop cycles; the first few go to reset and configuration.
    assert_true(n >= 190 && n <= 200);
    assert_true(ordered);
    assert_true(with_accel >= 90 && with_accel <= 100);
    assert_int_equal(ring.dropped(), 0);
    assert_true(gyro.health().healthy());
    assert_false(accel.health().healthy());
    assert_int_equal(sched.loops()[0]->stats().summary().activations, 200);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_conversions_against_the_datasheets),
        cmocka_unit_test(test_gyro_init_sequence_and_samples),
        cmocka_unit_test(test_accel_and_mag_init_sequences),
        cmocka_unit_test(test_wrong_chip_is_refused_and_retried),
        cmocka_unit_test(test_accel_identity_is_checked),
        cmocka_unit_test(test_nacks_are_counted_and_reset_the_chip),
        cmocka_unit_test(test_stuck_data_resets_the_chip),
        cmocka_unit_test(test_brown_out_is_noticed_and_reconfigured),
        cmocka_unit_test(test_register_that_does_not_stick_fails_configuration),
        cmocka_unit_test(test_imu_source_degrades_without_accel),
        cmocka_unit_test(test_imu_loop_on_the_scheduler),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
