// Logging (levels, rate limiting) and the command line of the suelo binary.
#include <sys/stat.h>
#include <string>
#include <vector>

#include "base/log.h"
#include "tests/support/cmocka.h"
#include "tests/support/dataset.h"
#include "tests/support/util.h"

using namespace suelo;
using test::contains;
using test::run_suelo;

namespace {

std::vector<std::string> g_lines;
int64_t g_now = 0;

void capture(log::Level, const char* line, void*) {
    g_lines.emplace_back(line);
}
int64_t fake_now() {
    return g_now;
}

int setup(void**) {
    g_lines.clear();
    g_now = 0;
    log::set_sink(capture, nullptr);
    log::set_time_source(fake_now);
    log::set_level(log::Level::kInfo);
    return 0;
}

int teardown(void**) {
    log::set_sink(nullptr, nullptr);
    log::set_time_source(nullptr);
    return 0;
}

void nack() {
    LOG_WARN_RL("i2c", "NACK from 0x%02x", 0x6b);
}

}  // namespace

static void test_levels_filter(void**) {
    LOG_INFO("t", "shown %d", 1);
    LOG_DEBUG("t", "hidden");
    log::set_level(log::Level::kError);
    LOG_WARN("t", "hidden too");
    LOG_ERROR("t", "shown %s", "again");
    assert_int_equal(g_lines.size(), 2);
    assert_string_equal(g_lines[0].c_str(), "t: shown 1");
    assert_string_equal(g_lines[1].c_str(), "t: shown again");
    log::Level l;
    assert_true(log::parse_level("debug", l));
    assert_int_equal(static_cast<int>(l), static_cast<int>(log::Level::kDebug));
    assert_false(log::parse_level("verbose", l));
}

static void test_repeated_errors_are_rate_limited(void**) {
    for (int i = 0; i < 100; ++i) {  // 100 NACKs within one second
        g_now += 10'000'000;
        nack();
    }
    assert_int_equal(g_lines.size(), log::RateLimit::kBurst);
    g_now += log::RateLimit::kWindowNs;  // a new window
    nack();
    assert_int_equal(g_lines.size(), log::RateLimit::kBurst + 1);
    assert_string_equal(g_lines.back().c_str(), "i2c: NACK from 0x6b (95 similar suppressed)");
    g_now += log::RateLimit::kWindowNs;
    nack();
    assert_string_equal(g_lines.back().c_str(), "i2c: NACK from 0x6b");
}

static void test_cli_help_and_usage_errors(void**) {
    auto r = run_suelo("--help");
    assert_int_equal(r.exit_code, 0);
    for (const char* c : {"run", "replay", "sim", "config"})
        assert_true(contains(r.output, c));
    for (const char* c : {"run", "replay", "sim", "config"}) {
        r = run_suelo(std::string(c) + " --help");
        assert_int_equal(r.exit_code, 0);
        assert_true(contains(r.output, std::string("usage: suelo ") + c));
    }
    r = run_suelo("replay --frobnicate");
    assert_int_equal(r.exit_code, 2);
    assert_true(contains(r.output, "unknown option '--frobnicate'"));
    assert_true(contains(r.output, "usage: suelo replay DATASET"));
    r = run_suelo("replay");
    assert_int_equal(r.exit_code, 2);
    // An option of another command, its value next: the option is named.
    r = run_suelo("config --route rect");
    assert_int_equal(r.exit_code, 2);
    assert_true(contains(r.output, "unknown option '--route'"));
#ifdef SUELO_HAVE_STATION
    r = run_suelo("station --baud fast");  // the station's own options, the same loop
    assert_int_equal(r.exit_code, 2);
    assert_true(contains(r.output, "suelo station: --baud 'fast'"));
    r = run_suelo("station --robot");
    assert_int_equal(r.exit_code, 2);
    assert_true(contains(r.output, "needs a value"));
#endif
    r = run_suelo("config --config");
    assert_int_equal(r.exit_code, 2);
    assert_true(contains(r.output, "needs a value"));
    r = run_suelo("dance");
    assert_int_equal(r.exit_code, 2);
    assert_true(contains(r.output, "unknown command 'dance'"));
    r = run_suelo("");
    assert_int_equal(r.exit_code, 2);
}

static void test_cli_config_print_and_errors(void**) {
    auto r = run_suelo("config --print");
    assert_int_equal(r.exit_code, 0);
    assert_true(contains(r.output, "[vo]\n"));
    assert_true(contains(r.output, "patch_size = 24\n"));
    assert_true(contains(r.output, "Table 5.1: PB3 = 0.6"));
    test::TempDir dir;
    dir.write("bad.conf", "[vo]\npatch_size = 500\n[imu]\nwho = 1\n");
    r = run_suelo("config --config " + dir.file("bad.conf"));
    assert_int_equal(r.exit_code, 1);
    assert_true(
        contains(r.output, dir.file("bad.conf") + ":2: vo.patch_size: 500 out of range [8, 128]"));
    assert_true(contains(r.output, dir.file("bad.conf") + ":4: imu.who: unknown key"));
    dir.write("good.conf", "[vo]\npatch_size = 40\n");
    r = run_suelo("config --print --config " + dir.file("good.conf"));
    assert_int_equal(r.exit_code, 0);
    assert_true(contains(r.output, "patch_size = 40\n"));
    // The signing key is checked as suelo run and sim load it.
    dir.write("zero.key", std::string(64, '0') + "\n");
    assert_int_equal(chmod(dir.file("zero.key").c_str(), 0600), 0);
    dir.write("key.conf", "[telemetry]\nsigning_key_file = " + dir.file("zero.key") + "\n");
    r = run_suelo("config --config " + dir.file("key.conf"));
    assert_int_equal(r.exit_code, 1);
    assert_true(contains(r.output, "telemetry.signing_key_file: " + dir.file("zero.key") +
                                       ": the signing key is all zeros"));
    dir.write("peer.conf", "[telemetry]\nudp_peer = foo:14550\n");
    r = run_suelo("config --config " + dir.file("peer.conf"));
    assert_int_equal(r.exit_code, 1);
    assert_true(contains(r.output, "telemetry.udp_peer: expected ipv4[:port]"));
    r = run_suelo("config --config /nonexistent.conf");
    assert_int_equal(r.exit_code, 1);
    assert_true(contains(r.output, "/nonexistent.conf: cannot open"));
}

static void test_cli_run_names_the_config_key_of_each_failure(void**) {
    // No I2C bus on this machine: the message names the key and the path.
    auto r = run_suelo("run --duration 1");
    assert_int_equal(r.exit_code, 1);
    assert_true(contains(r.output, "imu.i2c_bus: /dev/i2c-1: No such file or directory"));
    test::TempDir dir;
    dir.write("bus.conf", "[imu]\ni2c_bus = /dev/i2c-9\n");
    r = run_suelo("run --config " + dir.file("bus.conf"));
    assert_int_equal(r.exit_code, 1);
    assert_true(contains(r.output, "/dev/i2c-9"));
    // A key file others can read is refused before any device is touched.
    r = run_suelo("keygen " + dir.file("key"));
    assert_int_equal(r.exit_code, 0);
    assert_true(contains(r.output, "mode 0600"));
    r = run_suelo("keygen " + dir.file("key"));
    assert_int_equal(r.exit_code, 1);
    assert_true(contains(r.output, "not overwriting"));
    assert_int_equal(chmod(dir.file("key").c_str(), 0640), 0);
    dir.write("key.conf", "[telemetry]\nsigning_key_file = " + dir.file("key") + "\n");
    r = run_suelo("run --config " + dir.file("key.conf"));
    assert_int_equal(r.exit_code, 1);
    assert_true(contains(r.output, "telemetry.signing_key_file"));
    assert_true(contains(r.output, "chmod 600"));
    // Motors on but not wired in the config: every missing line is named.
    dir.write("motors.conf", "[motors]\nenabled = true\nin1_line = 3\npwm = software\n");
    r = run_suelo("run --config " + dir.file("motors.conf"));
    assert_int_equal(r.exit_code, 1);
    assert_true(contains(r.output, "motors.in2_line: must be set when motors.enabled is true"));
    assert_true(contains(r.output, "motors.in4_line"));
    assert_false(contains(r.output, "motors.in1_line"));
    assert_true(contains(r.output, "needs ena_line and enb_line"));
    r = run_suelo("run --duration -3");
    assert_int_equal(r.exit_code, 2);
    assert_true(contains(r.output, "not a positive number"));
}

// --save writes the effective configuration back to its file, whole: every
// key, documented, the file's own values kept; it loads back to the same
// configuration. An invalid file is left as it was; without --config there
// is nothing to write to.
static void test_cli_config_save_writes_the_file_whole(void**) {
    test::TempDir dir;
    dir.write("robot.conf", "[vo]\npatch_size = 40\n");
    auto r = run_suelo("config --config " + dir.file("robot.conf") + " --save");
    assert_int_equal(r.exit_code, 0);
    assert_true(contains(r.output, "saved to " + dir.file("robot.conf")));
    const std::string saved = test::read_file(dir.file("robot.conf"));
    assert_true(contains(saved, "patch_size = 40\n"));
    assert_true(contains(saved, "[telemetry]\n"));
    assert_true(contains(saved, "Table 5.1: PB3 = 0.6"));
    const auto printed = run_suelo("config --print --config " + dir.file("robot.conf"));
    assert_int_equal(printed.exit_code, 0);
    assert_true(contains(printed.output, saved));
    // Saving again changes nothing.
    r = run_suelo("config --config " + dir.file("robot.conf") + " --save");
    assert_int_equal(r.exit_code, 0);
    assert_true(test::read_file(dir.file("robot.conf")) == saved);

    dir.write("bad.conf", "[vo]\npatch_size = 500\n");
    r = run_suelo("config --config " + dir.file("bad.conf") + " --save");
    assert_int_equal(r.exit_code, 1);
    assert_true(test::read_file(dir.file("bad.conf")) == "[vo]\npatch_size = 500\n");
    r = run_suelo("config --save");
    assert_int_equal(r.exit_code, 2);
    assert_true(contains(r.output, "--save needs --config FILE"));
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_levels_filter, setup, teardown),
        cmocka_unit_test_setup_teardown(test_repeated_errors_are_rate_limited, setup, teardown),
        cmocka_unit_test(test_cli_help_and_usage_errors),
        cmocka_unit_test(test_cli_config_print_and_errors),
        cmocka_unit_test(test_cli_config_save_writes_the_file_whole),
        cmocka_unit_test(test_cli_run_names_the_config_key_of_each_failure),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
