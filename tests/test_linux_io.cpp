// Linux backends for PWM (sysfs), serial (termios), UDP and GPIO (libgpiod),
// each against an emulated kernel (FakeSys) or, for UDP, real loopback.
#include <arpa/inet.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <memory>
#include <string>

#include "hal/emu/manual_clock.h"
#include "hal/fake/fake_sys.h"
#include "hal/linux/gpio_gpiod.h"
#include "hal/linux/pwm_sysfs.h"
#include "hal/linux/serial_termios.h"
#include "hal/linux/udp_socket.h"
#include "tests/support/cmocka.h"

using namespace suelo::hal;

namespace {

const char* kChip = "/sys/class/pwm/pwmchip0";

// pwmchip0/export: writing a channel number creates pwmN/ and its attributes,
// as the kernel (and then udev) does.
class ExportNode final : public FakeNode {
  public:
    explicit ExportNode(FakeSys& sys) : sys_(sys) {}
    ssize_t write(const void* buf, size_t len) override {
        const std::string ch(static_cast<const char*>(buf), len);
        writes.push_back(ch);
        if (create) {
            const std::string dir = std::string(kChip) + "/pwm" + ch;
            for (const char* a : {"enable", "period", "duty_cycle"}) {
                attrs[a] = std::make_shared<FakeAttribute>("0");
                sys_.add(dir + "/" + a, attrs[a]);
            }
        }
        return static_cast<ssize_t>(len);
    }
    bool create = true;
    std::vector<std::string> writes;
    std::map<std::string, std::shared_ptr<FakeAttribute>> attrs;

  private:
    FakeSys& sys_;
};

}  // namespace

static void test_pwm_exports_and_orders_writes(void**) {
    FakeSys sys;
    ManualClock clock;
    auto exp = std::make_shared<ExportNode>(sys);
    sys.add(std::string(kChip) + "/export", exp);
    SysfsPwm pwm(sys, clock, "/sys/class/pwm", 0, 1);
    assert_int_equal(pwm.set_period_ns(1000), -EBADF);  // not opened
    assert_int_equal(pwm.open(), 0);
    assert_int_equal(exp->writes.size(), 1);
    assert_string_equal(exp->writes[0].c_str(), "1");
    assert_int_equal(pwm.enable(true), -EINVAL);    // no period yet
    assert_int_equal(pwm.set_period_ns(50000), 0);  // 20 kHz
    assert_int_equal(pwm.set_duty_ns(30000), 0);
    assert_int_equal(pwm.set_duty_ns(60000), -EINVAL);
    assert_int_equal(pwm.enable(true), 0);
    // Shrinking the period below the duty writes the duty first.
    assert_int_equal(pwm.set_period_ns(20000), 0);
    const auto& duty = exp->attrs["duty_cycle"]->writes();
    const auto& period = exp->attrs["period"]->writes();
    assert_int_equal(duty.size(), 2);
    assert_string_equal(duty[1].c_str(), "20000");
    assert_int_equal(period.size(), 2);
    assert_string_equal(period[1].c_str(), "20000");
    assert_string_equal(exp->attrs["enable"]->value().c_str(), "1");
    assert_int_equal(sys.open_fds(), 0);
}

static void test_pwm_already_exported_and_failures(void**) {
    FakeSys sys;
    ManualClock clock;
    auto exp = std::make_shared<ExportNode>(sys);
    sys.add(std::string(kChip) + "/export", exp);
    exp->write("0", 1);  // exported before we started
    exp->writes.clear();
    SysfsPwm pwm(sys, clock, "/sys/class/pwm", 0, 0);
    assert_int_equal(pwm.open(), 0);
    assert_int_equal(exp->writes.size(), 0);  // not exported twice
    exp->attrs["period"]->fail_writes(-EINVAL);
    assert_int_equal(pwm.set_period_ns(1000), -EINVAL);
    assert_int_equal(pwm.faults(), 1);
}

static void test_pwm_attributes_that_never_appear_time_out(void**) {
    FakeSys sys;
    ManualClock clock;
    auto exp = std::make_shared<ExportNode>(sys);
    exp->create = false;
    sys.add(std::string(kChip) + "/export", exp);
    SysfsPwm pwm(sys, clock, "/sys/class/pwm", 0, 2);
    assert_int_equal(pwm.open(), -ENOENT);
    // Waited on the HAL clock, bounded: about 200 ms, no more.
    assert_true(clock.now() >= 200 * kNsPerMs);
    assert_true(clock.now() < 210 * kNsPerMs);
    SysfsPwm nochip(sys, clock, "/sys/class/pwm", 3, 0);
    assert_int_equal(nochip.open(), -ENOENT);
}

static void test_serial_raw_8n1(void**) {
    FakeSys sys;
    auto tty = std::make_shared<FakeTty>();
    sys.add("/dev/ttyS1", tty);
    TermiosSerial port(sys, "/dev/ttyS1", 115200);
    assert_int_equal(port.open(), 0);
    const termios& t = tty->settings();
    assert_int_equal(cfgetospeed(&t), B115200);
    assert_int_equal(cfgetispeed(&t), B115200);
    assert_int_equal(t.c_cflag & CSIZE, CS8);
    assert_int_equal(t.c_cflag & (PARENB | CSTOPB | CRTSCTS), 0);
    assert_int_equal(t.c_lflag & (ICANON | ECHO), 0);
    assert_int_equal(t.c_oflag & OPOST, 0);
    const uint8_t msg[] = "0.010 1.000 2.000\n";
    assert_int_equal(port.write(msg, sizeof msg - 1), sizeof msg - 1);
    assert_string_equal(tty->output.c_str(), "0.010 1.000 2.000\n");
    uint8_t buf[8];
    assert_int_equal(port.read(buf, sizeof buf), 0);  // nothing waiting: 0, not an error
    tty->input = "hi";
    assert_int_equal(port.read(buf, sizeof buf), 2);
    assert_memory_equal(buf, "hi", 2);
}

static void test_serial_errors(void**) {
    FakeSys sys;
    sys.add("/dev/null-ish", std::make_shared<FakeAttribute>());  // not a tty
    TermiosSerial bad_baud(sys, "/dev/ttyS1", 12345);
    assert_int_equal(bad_baud.open(), -EINVAL);
    TermiosSerial missing(sys, "/dev/ttyS9", 115200);
    assert_int_equal(missing.open(), -ENOENT);
    TermiosSerial not_tty(sys, "/dev/null-ish", 115200);
    assert_int_equal(not_tty.open(), -ENOTTY);
    assert_int_equal(sys.open_fds(), 0);
    uint8_t b = 0;
    assert_int_equal(not_tty.write(&b, 1), -EBADF);
}

static void test_udp_loopback_round_trip(void**) {
    Sys& sys = linux_sys();
    UdpSocket rx(sys), tx(sys);
    Endpoint any_local{0x7f000001, 0};
    assert_int_equal(rx.open(any_local, Endpoint{0x7f000001, 9}), 0);
    assert_true(rx.local().port != 0);
    assert_int_equal(tx.open(any_local, rx.local()), 0);
    uint8_t buf[16];
    Endpoint from{};
    assert_int_equal(rx.receive(buf, sizeof buf, &from), -EAGAIN);  // nothing yet
    assert_int_equal(rx.wait(0), 0);
    // The receive queue is enlarged as far as net.core.rmem_max allows.
    int rmem_max = 0;
    std::ifstream("/proc/sys/net/core/rmem_max") >> rmem_max;
    assert_int_equal(rx.receive_buffer(), 2 * std::min(UdpSocket::kReceiveBuffer, rmem_max));
    const uint8_t msg[] = "pose 1 2 3";
    assert_int_equal(tx.send(msg, sizeof msg), sizeof msg);
    assert_int_equal(rx.wait(suelo::hal::kNsPerSec), 1);  // arrives at once on loopback
    ssize_t n = rx.receive(buf, sizeof buf, &from);
    assert_int_equal(n, sizeof msg);
    assert_memory_equal(buf, msg, sizeof msg);
    assert_true(from == tx.local());
    // A datagram longer than the buffer is cut and counted, not silently.
    uint8_t big[64];
    std::memset(big, 'x', sizeof big);
    assert_int_equal(tx.send(big, sizeof big), sizeof big);
    n = -EAGAIN;
    for (int i = 0; i < 1000 && n == -EAGAIN; ++i)
        n = rx.receive(buf, sizeof buf, &from);
    assert_int_equal(n, sizeof buf);
    assert_int_equal(rx.truncated(), 1);
    // An empty datagram reads as 0 bytes, not as "nothing waiting".
    assert_int_equal(tx.send(msg, 0), 0);
    n = -EAGAIN;
    for (int i = 0; i < 1000 && n == -EAGAIN; ++i)
        n = rx.receive(buf, sizeof buf, &from);
    assert_int_equal(n, 0);
    assert_int_equal(rx.receive(buf, sizeof buf, &from), -EAGAIN);
}

static void test_endpoint_parsing(void**) {
    Endpoint e;
    assert_int_equal(parse_endpoint("127.0.0.1:14550", 1, e), 0);
    assert_int_equal(e.ipv4, 0x7f000001);
    assert_int_equal(e.port, 14550);
    assert_int_equal(parse_endpoint("10.1.2.3", 14550, e), 0);
    assert_int_equal(e.port, 14550);
    for (const char* bad : {"", ":14550", "localhost:1", "1.2.3.4:", "1.2.3.4:0", "1.2.3.4:70000",
                            "1.2.3.4:12ab", "1.2.3:5"})
        assert_int_equal(parse_endpoint(bad, 1, e), -EINVAL);
}

static void test_gpiod_reports_missing_chip(void**) {
    GpiodOutput line;
    assert_int_equal(line.set(true), -EBADF);  // not opened
    const int r = line.open("/dev/gpiochip-does-not-exist", 3, false, "suelo-test");
    assert_true(r == -ENOENT || r == -ENODEV);
    assert_int_equal(line.set(true), -EBADF);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pwm_exports_and_orders_writes),
        cmocka_unit_test(test_pwm_already_exported_and_failures),
        cmocka_unit_test(test_pwm_attributes_that_never_appear_time_out),
        cmocka_unit_test(test_serial_raw_8n1),
        cmocka_unit_test(test_serial_errors),
        cmocka_unit_test(test_udp_loopback_round_trip),
        cmocka_unit_test(test_endpoint_parsing),
        cmocka_unit_test(test_gpiod_reports_missing_chip),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
