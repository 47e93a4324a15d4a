#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "firmware/config/camera_config.h"
#include "firmware/config/config.h"
#include "firmware/robot/pipeline_config.h"
#include "tests/support/cmocka.h"
#include "tests/support/util.h"

using namespace suelo;

namespace {

std::vector<ConfigError> load(const std::string& text, Config& cfg) {
    std::vector<ConfigError> errors;
    load_config_string(text, "t.conf", cfg, errors);
    return errors;
}

std::string print_to_string(const Config& cfg) {
    char* buf = nullptr;
    size_t len = 0;
    FILE* f = open_memstream(&buf, &len);
    print_config(cfg, f);
    std::fclose(f);
    std::string s(buf, len);
    std::free(buf);
    return s;
}

}  // namespace

static void test_defaults_are_valid_and_from_the_thesis(void**) {
    Config cfg;
    std::vector<ConfigError> errors;
    assert_true(validate_config(cfg, errors));
    assert_int_equal(errors.size(), 0);
    assert_int_equal(cfg.vo.patch_size, 24);   // suelo's (Table 6.2: 32, in-patch rotation)
    assert_int_equal(cfg.vo.search_area, 52);  // the same +/-14 px search as Table 6.2's 60
    assert_true(cfg.fusion.lowpass_accel_alpha == 0.9);  // Table 5.1 PB1
    assert_true(cfg.fusion.lowpass_gyro_alpha == 0.6);   // Table 5.1 PB3
    assert_true(cfg.fusion.complementary_alpha == 0.8);  // Table 5.1 FC
    assert_int_equal(cfg.scheduler.imu_rate_hz, 100);
    assert_int_equal(cfg.scheduler.integrator_period_ms, 100);
    // Every key is documented with where its default comes from.
    for (const auto& k : config_keys()) {
        assert_true(std::strlen(k.doc) > 0);
        assert_true(std::strlen(k.source) > 0);
    }
}

static void test_valid_file_sets_values(void**) {
    Config cfg;
    const auto errors = load(
        "; comment\n"
        "[vo]\n"
        "patch_size = 40\n"
        "motion_model = mean   ; the thesis's Eq. 5.20\n"
        "\n"
        "[imu]\n"
        "gyro_address = 0x6a\n"
        "[scheduler]\n"
        "lock_memory = off\n"
        "[camera]\n"
        "height_above_floor_m = 0.035\n"
        "[telemetry]\n"
        "serial_port = /dev/ttyS1\n",
        cfg);
    assert_int_equal(errors.size(), 0);
    assert_int_equal(cfg.vo.patch_size, 40);
    assert_string_equal(cfg.vo.motion_model.c_str(), "mean");
    assert_int_equal(cfg.imu.gyro_address, 0x6a);
    assert_false(cfg.scheduler.lock_memory);
    assert_true(cfg.camera.height_above_floor_m == 0.035);
    assert_string_equal(cfg.telemetry.serial_port.c_str(), "/dev/ttyS1");
    assert_int_equal(cfg.vo.search_area, 52);  // untouched keys keep defaults
}

static void test_every_error_is_reported_with_its_line(void**) {
    Config cfg;
    const auto errors = load(
        "[vo]\n"                       // 1
        "patch_size = 32\n"            // 2
        "patchsize = 40\n"             // 3 unknown key
        "search_area = sixty\n"        // 4 not an integer
        "min_edge_pixels = 99999\n"    // 5 out of range
        "[scheduler]\n"                // 6
        "lock_memory = maybe\n"        // 7 not a boolean
        "[vo]\n"                       // 8
        "patch_size = 24\n"            // 9 set twice
        "motion_model = affine\n"      // 10 not a choice
        "[nonsense]\n"                 // 11
        "x = 1\n"                      // 12 unknown section
        "[fusion]\n"                   // 13
        "lowpass_gyro_alpha = 1.5\n",  // 14 out of range
        cfg);
    const std::vector<std::string> expect = {
        "t.conf:3: vo.patchsize: unknown key",
        "t.conf:4: vo.search_area: not an integer: 'sixty'",
        "t.conf:5: vo.min_edge_pixels: 99999 out of range [0, 16384]",
        "t.conf:7: scheduler.lock_memory: not a boolean (true/false): 'maybe'",
        "t.conf:9: vo.patch_size: set twice",
        "t.conf:10: vo.motion_model: 'affine' is not one of se2|mean",
        "t.conf:12: nonsense.x: unknown key",
        "t.conf:14: fusion.lowpass_gyro_alpha: 1.5 out of range [0, 0.999]",
    };
    assert_int_equal(errors.size(), expect.size());
    for (size_t i = 0; i < expect.size(); ++i)
        assert_string_equal(errors[i].str().c_str(), expect[i].c_str());
    // Valid lines still applied, invalid ones did not change anything.
    assert_int_equal(cfg.vo.patch_size, 32);
    assert_int_equal(cfg.vo.search_area, 52);
}

static void test_syntax_error_and_key_outside_section(void**) {
    Config cfg;
    auto errors = load("[vo]\npatch_size = 32\nthis line has no equals sign\n", cfg);
    assert_int_equal(errors.size(), 1);
    assert_string_equal(errors[0].str().c_str(),
                        "t.conf:3: syntax error: expected 'key = value' or '[section]'");
    Config cfg2;
    errors = load("patch_size = 32\n", cfg2);
    assert_int_equal(errors.size(), 1);
    assert_string_equal(errors[0].str().c_str(),
                        "t.conf:1: .patch_size: key outside any [section]");
}

static void test_overlong_line_is_an_error_not_a_cut(void**) {
    Config cfg;
    const std::string longval(300, 'x');
    auto errors = load("[camera]\ndevice = /dev/" + longval + "\n[vo]\npatch_size = 40\n", cfg);
    assert_int_equal(errors.size(), 1);
    assert_true(test::contains(errors[0].str(), "t.conf:2: line longer than"));
    assert_string_equal(cfg.camera.device.c_str(), "/dev/video0");  // not a truncated path
    assert_int_equal(cfg.vo.patch_size, 40);                        // later lines still read
}

static void test_integer_rejects_trailing_junk_and_empty(void**) {
    Config cfg;
    auto errors = load("[vo]\npatch_size = 32px\nsearch_area =\n", cfg);
    assert_int_equal(errors.size(), 2);
    assert_string_equal(errors[0].str().c_str(), "t.conf:2: vo.patch_size: not an integer: '32px'");
    assert_string_equal(errors[1].str().c_str(), "t.conf:3: vo.search_area: not an integer: ''");
}

// Found by fuzzing (tests/fuzz/found/config/semicolon-value): `texture
// =;floor.png` loaded as ";floor.png", but --print wrote `texture =
// ;floor.png`, which reads back as an empty value and a comment.
static void test_a_value_that_would_print_as_a_comment_is_refused(void**) {
    Config cfg;
    auto errors = load("[sim]\ntexture =;floor.png\n[camera]\ndevice =#0\n", cfg);
    assert_int_equal(errors.size(), 2);
    assert_true(errors[0].str().find("t.conf:2: sim.texture: a value may not start with ';'") == 0);
    assert_true(errors[1].str().find("t.conf:4: camera.device:") == 0);
}

static void test_cross_key_validation(void**) {
    Config cfg;
    cfg.vo.patch_size = 64;
    cfg.vo.search_area = 60;
    cfg.telemetry.serial_baud = 100000;
    cfg.telemetry.udp_peer = "localhost";
    std::vector<ConfigError> errors;
    assert_false(validate_config(cfg, errors));
    assert_int_equal(errors.size(), 3);
    assert_string_equal(errors[0].key.c_str(), "vo.search_area");
    assert_string_equal(errors[1].key.c_str(), "telemetry.udp_peer");
    assert_string_equal(errors[2].key.c_str(), "telemetry.serial_baud");
}

// Issue 13.13: what the table or the parser let through wrongly.
static void test_integers_are_decimal(void**) {
    Config cfg;
    auto errors = load(
        "[camera]\nfps = 010\nwidth = 0640\n[imu]\ngyro_address = 0x6a\n"
        "accel_address = 25\nmag_address = 0x\n",
        cfg);
    assert_int_equal(cfg.camera.fps, 10);          // strtoll base 0 read 8
    assert_int_equal(cfg.camera.width, 640);       // and 416
    assert_int_equal(cfg.imu.gyro_address, 0x6a);  // addresses also in hex, as --print writes
    assert_int_equal(cfg.imu.accel_address, 25);
    assert_int_equal(errors.size(), 1);
    assert_string_equal(errors[0].str().c_str(), "t.conf:7: imu.mag_address: not an integer: '0x'");
    errors = load("[camera]\nfps = 0x10\n", cfg);  // hex only where the key says so
    assert_int_equal(errors.size(), 1);
    assert_string_equal(errors[0].str().c_str(), "t.conf:2: camera.fps: not an integer: '0x10'");
}

static void test_a_nul_byte_is_refused(void**) {
    Config cfg;
    const std::string text("[camera]\nfps = 30\n\0\n[camera]\nfps = 1000\n", 37);
    auto errors = load(text, cfg);
    assert_int_equal(errors.size(), 1);
    assert_string_equal(errors[0].str().c_str(), "t.conf:3: a NUL byte: not a text file");
    // Within a line, what followed it used to vanish: "width = 64" read as 64.
    errors = load(std::string("[camera]\nwidth = 64\0"
                              "0\n",
                              22),
                  cfg);
    assert_int_equal(errors.size(), 1);
    assert_string_equal(errors[0].str().c_str(), "t.conf:2: a NUL byte: not a text file");
}

static void test_what_the_programs_refuse_the_check_refuses(void**) {
    Config cfg;
    for (const char* peer : {"foo:14550", "999.1.1.1:99999", "127.0.0.1:0", "1.2.3.4:"}) {
        cfg.telemetry.udp_peer = peer;
        std::vector<ConfigError> errors;
        assert_false(validate_config(cfg, errors));
        assert_int_equal(errors.size(), 1);
        assert_string_equal(errors[0].key.c_str(), "telemetry.udp_peer");
    }
    cfg.telemetry.udp_peer = "10.0.0.2";  // the default port, as suelo run takes it
    cfg.telemetry.udp_bind = "0.0.0.0:70000";
    std::vector<ConfigError> errors;
    assert_false(validate_config(cfg, errors));
    assert_int_equal(errors.size(), 1);
    assert_string_equal(errors[0].key.c_str(), "telemetry.udp_bind");
    // Four direction lines on one GPIO, and an enable on a direction line.
    cfg = Config{};
    cfg.motors.enabled = true;
    cfg.motors.in1_line = cfg.motors.in2_line = cfg.motors.in3_line = cfg.motors.in4_line = 17;
    cfg.motors.pwm = "software";
    cfg.motors.ena_line = 17;
    cfg.motors.enb_line = 22;
    errors.clear();
    assert_false(validate_config(cfg, errors));
    assert_int_equal(errors.size(), 4);
    assert_string_equal(errors[0].str().c_str(),
                        "config: motors.in2_line: line 17 is already motors.in1_line's");
    assert_string_equal(errors[3].key.c_str(), "motors.ena_line");
    cfg.motors.in2_line = 18;
    cfg.motors.in3_line = 19;
    cfg.motors.in4_line = 20;
    cfg.motors.ena_line = 21;
    errors.clear();
    assert_true(validate_config(cfg, errors));
    // suelo sim's check, now the config's.
    cfg.sim.texture_size = 1000;
    assert_false(validate_config(cfg, errors));
    assert_string_equal(errors[0].str().c_str(),
                        "config: sim.texture_size: 1000 is not a power of two");
    cfg.sim.texture_size = 4096;
    cfg.sim.tile_mm = 0.3;  // three 0.1 mm texels
    errors.clear();
    assert_false(validate_config(cfg, errors));
    assert_int_equal(errors.size(), 1);
    assert_string_equal(errors[0].key.c_str(), "sim.tile_mm");
    cfg.sim.tile_mm = 0.0;
    cfg.camera.height_above_floor_m = 0.009;  // bumps of 10 mm would reach the camera
    cfg.sim.relief_mm = 10.0;
    errors.clear();
    assert_false(validate_config(cfg, errors));
    assert_int_equal(errors.size(), 1);
    assert_string_equal(errors[0].key.c_str(), "sim.relief_mm");
    cfg.sim.relief_mm = 0.0;
    cfg.camera.height_above_floor_m = 0.05;
    cfg.sim.stall_every_s = 20;  // a stall as long as its period never ends
    cfg.sim.stall_s = 20;
    errors.clear();
    assert_false(validate_config(cfg, errors));
    assert_int_equal(errors.size(), 1);
    assert_string_equal(errors[0].key.c_str(), "sim.stall_s");
    cfg.sim.stall_s = 19.99;  // windows of 10 ms between the stalls: one frame at most
    errors.clear();
    assert_false(validate_config(cfg, errors));
    cfg.sim.stall_s = 8;
    errors.clear();
    assert_true(validate_config(cfg, errors));
}

static void test_missing_file(void**) {
    Config cfg;
    std::vector<ConfigError> errors;
    assert_false(load_config_file("/nonexistent/suelo.conf", cfg, errors));
    assert_int_equal(errors.size(), 1);
    assert_string_equal(errors[0].str().c_str(),
                        "/nonexistent/suelo.conf: cannot open: No such file or directory");
}

static void test_print_round_trips(void**) {
    Config cfg;
    cfg.vo.patch_size = 40;
    cfg.imu.mag_address = 0x1e;
    cfg.fusion.complementary_alpha = 0.123456789012345;
    cfg.telemetry.serial_port = "/dev/ttyUSB0";
    const std::string printed = print_to_string(cfg);
    assert_true(test::contains(printed, "[vo]\n"));
    assert_true(test::contains(printed, "patch_size = 40\n"));
    assert_true(test::contains(printed, "mag_address = 0x1e\n"));
    assert_true(test::contains(printed, "Table 5.1: FC = 0.8"));
    Config back;
    const auto errors = load(printed, back);
    assert_int_equal(errors.size(), 0);
    assert_string_equal(print_to_string(back).c_str(), printed.c_str());
    assert_true(back.fusion.complementary_alpha == cfg.fusion.complementary_alpha);
}

static void test_camera_mounting_from_config(void**) {
    Config cfg;
    CameraGeometry g = camera_from_config(cfg);
    const CameraGeometry def;
    for (int i = 0; i < 9; ++i)
        assert_true(std::fabs(g.R_bc[i] - def.R_bc[i]) < 1e-12);
    // Image up = forward: a pixel above the centre lies ahead of the robot.
    double X, Y;
    assert_true(pixel_to_floor(g, g.cx, g.cy - 42.0, X, Y));
    assert_true(X > 0 && std::fabs(Y) < 1e-12);
    // Turned 90 degrees counter-clockwise: image up now points left.
    cfg.camera.mount_yaw_deg = 90.0;
    cfg.camera.offset_x_m = 0.03;
    g = camera_from_config(cfg);
    assert_true(pixel_to_floor(g, g.cx, g.cy - 42.0, X, Y));
    assert_true(std::fabs(X - 0.03) < 1e-12 && Y > 0);
}

// vo.aligner / vo.aligner_cost: the names vo/aligners.h knows, mapped to
// the pipeline's parameters; anything else refused with the choices.
static void test_aligner_keys(void**) {
    Config cfg;
    const CameraGeometry cam;
    PipelineParams p = pipeline_params(cfg, cam, 320, 240, true);
    assert_int_equal(p.vo.aligner, vo::Aligner::kDefault);
    assert_int_equal(p.vo.align.cost, vo::AlignCost::kZeroMean);
    assert_int_equal(load("[vo]\naligner = levenberg-marquardt\naligner_cost = ssd\n", cfg).size(),
                     0);
    p = pipeline_params(cfg, cam, 320, 240, true);
    assert_int_equal(p.vo.aligner, vo::Aligner::kLevenbergMarquardt);
    assert_int_equal(p.vo.align.cost, vo::AlignCost::kSsd);
    for (const char* name :
         {"exhaustive", "gradient", "gauss-newton", "inverse-compositional", "pso", "default"}) {
        Config c;
        assert_int_equal(load(std::string("[vo]\naligner = ") + name + "\n", c).size(), 0);
        vo::Aligner a = vo::Aligner::kDefault;
        assert_true(vo::parse_aligner(c.vo.aligner.c_str(), a));
        assert_string_equal(vo::aligner_name(pipeline_params(c, cam, 320, 240, true).vo.aligner),
                            name);
    }
    Config bad;
    const auto errors = load("[vo]\naligner = newton\naligner_cost = sad\n", bad);
    assert_int_equal(errors.size(), 2);
    assert_string_equal(errors[0].str().c_str(),
                        "t.conf:2: vo.aligner: 'newton' is not one of default|exhaustive|gradient|"
                        "gauss-newton|inverse-compositional|levenberg-marquardt|pso");
    assert_string_equal(errors[1].str().c_str(),
                        "t.conf:3: vo.aligner_cost: 'sad' is not one of zero-mean|ssd");
    assert_string_equal(bad.vo.aligner.c_str(), "default");  // unchanged
}

// Issue 23 item 5: what counts frames follows camera.fps (the frame loop's
// interval, the fixed-pattern average's span: 11.4 s at 90 and at 30 fps).
static void test_frame_counts_follow_the_camera_rate(void**) {
    const CameraGeometry cam;
    Config c90;
    PipelineParams p = pipeline_params(c90, cam, 320, 240, true);
    assert_int_equal(p.frame_interval, 11111111);
    assert_int_equal(p.vo.fixed_pattern.frames, 1026);
    Config c30;
    assert_int_equal(load("[camera]\nfps = 30\n", c30).size(), 0);
    p = pipeline_params(c30, cam, 320, 240, true);
    assert_int_equal(p.frame_interval, 33333333);
    assert_int_equal(p.vo.fixed_pattern.frames, 342);
    set_frame_rate(p, 200.0);  // a replay at its recording's rate
    assert_int_equal(p.frame_interval, 5000000);
    assert_int_equal(p.vo.fixed_pattern.frames, 2280);
    assert_int_equal(vo::fixed_pattern_frames(1.0), 16);  // never below 16
}

// Issue 24 item 11: CR-only line ends lost every setting ("valid"), text
// after a section header was ignored, ';' comments were taken and '#' ones
// refused, and float keys read hex.
static void test_line_ends_headers_comments_and_decimal_floats(void**) {
    Config cfg;
    auto errors = load("[camera]\rfps = 30\r", cfg);
    assert_int_equal(errors.size(), 1);
    assert_string_equal(errors[0].str().c_str(),
                        "t.conf:1: a carriage return without a line feed: line ends must be "
                        "'\\n' or '\\r\\n'");
    Config crlf;
    assert_int_equal(load("[camera]\r\nfps = 30\r\n", crlf).size(), 0);
    assert_int_equal(crlf.camera.fps, 30);
    errors = load("[camera] junk\nfps = 30\n", cfg);
    assert_true(errors.size() >= 1);  // and fps then outside any section
    assert_int_equal(errors[0].line, 1);
    assert_true(test::contains(errors[0].reason, "text after the section header"));
    Config c;
    assert_int_equal(load("[camera] ; why\nfps = 45 ; a comment\n[imu] # too\n", c).size(), 0);
    assert_int_equal(c.camera.fps, 45);
    Config h;
    assert_int_equal(load("[camera]\nfps = 60 # a comment\n", h).size(), 0);
    assert_int_equal(h.camera.fps, 60);
    for (const char* v : {"0x10", "0x1p-3", "infinity", "1e1x"}) {
        errors = load(std::string("[camera]\nheight_above_floor_m = ") + v + "\n", cfg);
        assert_int_equal(errors.size(), 1);
        assert_true(test::contains(errors[0].reason, "not a decimal number"));
    }
    Config d;
    assert_int_equal(load("[camera]\nheight_above_floor_m = 5.5e-2\n", d).size(), 0);
    assert_true(d.camera.height_above_floor_m == 5.5e-2);
}

// An indented key is a key (inih would have continued the previous value
// with it: "sim.specular: set twice").
static void test_indented_lines_are_keys(void**) {
    Config c;
    const auto errors =
        load("[sim]\nspecular = 40\n  specular_px = 120\n\t[camera]\n\tfps = 30\n", c);
    assert_int_equal(errors.size(), 0);
    assert_true(c.sim.specular == 40);
    assert_true(c.sim.specular_px == 120);
    assert_int_equal(c.camera.fps, 30);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_defaults_are_valid_and_from_the_thesis),
        cmocka_unit_test(test_valid_file_sets_values),
        cmocka_unit_test(test_every_error_is_reported_with_its_line),
        cmocka_unit_test(test_syntax_error_and_key_outside_section),
        cmocka_unit_test(test_integer_rejects_trailing_junk_and_empty),
        cmocka_unit_test(test_overlong_line_is_an_error_not_a_cut),
        cmocka_unit_test(test_cross_key_validation),
        cmocka_unit_test(test_a_value_that_would_print_as_a_comment_is_refused),
        cmocka_unit_test(test_integers_are_decimal),
        cmocka_unit_test(test_a_nul_byte_is_refused),
        cmocka_unit_test(test_what_the_programs_refuse_the_check_refuses),
        cmocka_unit_test(test_missing_file),
        cmocka_unit_test(test_print_round_trips),
        cmocka_unit_test(test_camera_mounting_from_config),
        cmocka_unit_test(test_aligner_keys),
        cmocka_unit_test(test_line_ends_headers_comments_and_decimal_floats),
        cmocka_unit_test(test_indented_lines_are_keys),
        cmocka_unit_test(test_frame_counts_follow_the_camera_rate),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
