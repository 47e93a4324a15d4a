// suelo replay on datasets the test writes itself: accuracy against the
// known drive, bit-for-bit determinism, and every kind of bad input.
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "app/replay_runner.h"
#include "base/camera_model.h"
#include "dataset/euroc_dataset.h"
#include "drivers/png_decoder.h"
#include "tests/support/cmocka.h"
#include "tests/support/dataset.h"
#include "tests/support/util.h"

using namespace suelo;
using test::contains;

namespace {

struct TumPose {
    double t, x, y, yaw;
};

std::vector<TumPose> read_tum(const std::string& path) {
    std::vector<TumPose> out;
    std::ifstream in(path);
    std::string line;
    while (std::getline(in, line)) {
        if (line.empty() || line[0] == '#') continue;
        std::istringstream ss(line);
        double t, x, y, z, qx, qy, qz, qw;
        ss >> t >> x >> y >> z >> qx >> qy >> qz >> qw;
        out.push_back(TumPose{t, x, y, 2 * std::atan2(qz, qw)});
    }
    return out;
}

Config test_config() {
    Config cfg;
    cfg.imu.calibration_samples = 20;  // the first 0.2 s of the 0.3 s rest
    cfg.scheduler.lock_memory = false;
    return cfg;
}

int replay(const std::string& ds, const std::string& out, ReplaySummary& sum,
           bool vision_only = false, const Config& cfg = test_config()) {
    ReplayOptions o;
    o.dataset = ds;
    o.trajectory = out;
    o.vision_only = vision_only;
    o.quiet = true;
    return run_replay(o, cfg, sum);
}

double wrap(double a) {
    return std::atan2(std::sin(a), std::cos(a));
}

}  // namespace

static void test_replay_follows_the_drive(void**) {
    test::TempDir dir;
    test::DriveSpec d;
    const auto w = test::write_dataset(dir.path(), d);
    ReplaySummary sum;
    assert_int_equal(replay(dir.path(), dir.file("out.tum"), sum), 0);
    assert_int_equal(sum.frames, w.t.size());
    assert_int_equal(sum.skipped, 0);
    assert_int_equal(sum.invalid_motion, 0);
    const auto est = read_tum(dir.file("out.tum"));
    assert_int_equal(est.size(), w.t.size());
    const test::Pose2& end = w.truth.back();
    const double dist = d.speed * (d.duration_s - d.rest_s);
    const double err = std::hypot(est.back().x - end.x, est.back().y - end.y);
    std::printf("# %zu frames, %.1f mm driven, end error %.3f mm, yaw error %.3f deg\n", est.size(),
                dist * 1e3, err * 1e3, wrap(est.back().yaw - end.yaw) * 180 / M_PI);
    assert_true(err < 0.01 * dist);
    assert_true(std::fabs(wrap(est.back().yaw - end.yaw)) < 0.2 * M_PI / 180);
    assert_true(std::fabs(est.front().t - w.t.front()) < 1e-9);
    // Vision only gives the same kind of answer without the IMU.
    ReplaySummary vs;
    assert_int_equal(replay(dir.path(), dir.file("vision.tum"), vs, true), 0);
    const auto ev = read_tum(dir.file("vision.tum"));
    assert_true(std::hypot(ev.back().x - end.x, ev.back().y - end.y) < 0.01 * dist);
}

static void test_replay_is_deterministic(void**) {
    test::TempDir dir;
    test::DriveSpec d;
    d.duration_s = 0.6;
    test::write_dataset(dir.path(), d);
    ReplaySummary a, b;
    assert_int_equal(replay(dir.path(), dir.file("a.tum"), a), 0);
    assert_int_equal(replay(dir.path(), dir.file("b.tum"), b), 0);
    const std::string ta = test::read_file(dir.file("a.tum"));
    assert_true(ta.size() > 1000);
    assert_string_equal(ta.c_str(), test::read_file(dir.file("b.tum")).c_str());
}

// A camera outage longer than the IMU ring ever held (6 s at 100 Hz: 600
// samples; the frame loop used to be what emptied a 512-sample ring) in a
// turn: the heading is the gyro's, the summary names the gap, gyro-only
// poses went to the stream and none into the trajectory file.
static void test_camera_outage_in_a_turn_keeps_the_gyro_heading(void**) {
    test::TempDir dir;
    test::DriveSpec d;
    d.fps = 30;
    d.duration_s = 8.0;
    d.gap_from_s = 1.0;
    d.gap_until_s = 7.0;
    d.write_groundtruth = true;
    const auto w = test::write_dataset(dir.path(), d);
    ReplaySummary sum;
    assert_int_equal(replay(dir.path(), dir.file("out.tum"), sum), 0);
    const auto est = read_tum(dir.file("out.tum"));
    assert_int_equal(est.size(), w.t.size());  // a frame's pose each, nothing else
    const double yaw_err = wrap(est.back().yaw - w.truth.back().yaw) * 180 / M_PI;
    std::printf("# %zu frames, outage %.2f s, final yaw error %.3f deg, %llu gyro-only poses\n",
                est.size(), sum.degraded.longest_outage_s, yaw_err,
                static_cast<unsigned long long>(sum.degraded.gyro_only_poses));
    assert_true(std::fabs(yaw_err) < 0.5);  // 103 deg turned in the outage
    assert_int_equal(sum.degraded.outages, 1);
    assert_true(std::fabs(sum.degraded.longest_outage_s - 6.0) < 0.05);
    assert_true(std::fabs(sum.degraded.longest_outage_at_s - 1.0) < 0.05);
    assert_true(sum.degraded.gyro_only_poses >= 100);  // every 50 ms of the 6 s, but the first few
    assert_true(sum.camera_ended_early_s == 0);
    // The camera ends 0.55 s before the IMU: said, not passed over.
    const std::string index = dir.path() + "/mav0/cam0/data.csv";
    std::string kept;
    std::istringstream rows(test::read_file(index));
    for (std::string row; std::getline(rows, row);)
        if (row[0] == '#' || std::stoll(row) < 7500000000LL) kept += row + "\n";
    test::write_file(index, kept);
    assert_int_equal(replay(dir.path(), dir.file("out.tum"), sum), 0);
    assert_true(std::fabs(sum.camera_ended_early_s - 0.55) < 0.05);
}

// The same drive from an IMU at 50 Hz to 10 kHz (the 100 Hz samples
// resampled): the heading within 0.1 deg of the 100 Hz one. The rest
// windows (calibration, zero-rate updates) and the angle history are spans
// of time: counted in samples, 10 kHz calibrated on 2 ms of data.
static void test_imu_rate_does_not_change_the_heading(void**) {
    test::TempDir dir;
    test::DriveSpec d;
    d.gyro_noise = 0.004;
    const auto w = test::write_dataset(dir.path(), d);  // the frames once, the IMU per rate
    double yaw100 = NAN;
    for (double hz : {100.0, 50.0, 10000.0}) {
        d.imu_hz = hz;
        test::write_imu(dir.path(), d);
        ReplaySummary sum;
        assert_int_equal(replay(dir.path(), dir.file("out.tum"), sum), 0);
        const auto est = read_tum(dir.file("out.tum"));
        assert_int_equal(est.size(), w.t.size());
        const double yaw = est.back().yaw * 180 / M_PI;
        if (std::isnan(yaw100)) yaw100 = yaw;
        std::printf("# IMU at %5.0f Hz: final yaw %.3f deg (%+.3f from 100 Hz)\n", hz, yaw,
                    yaw - yaw100);
        assert_true(std::fabs(yaw - yaw100) < 0.1);
    }
}

static void test_bad_frames_are_skipped_and_counted(void**) {
    test::TempDir dir;
    test::DriveSpec d;
    d.duration_s = 0.6;
    const auto w = test::write_dataset(dir.path(), d);
    const std::string data = dir.path() + "/mav0/cam0/data/";
    auto name = [&](int k) { return data + std::to_string(std::llround(w.t[k] * 1e9)) + ".jpg"; };
    test::write_file(name(10), "this is not a jpeg at all");  // corrupt
    const std::string good = test::read_file(name(20));
    test::write_file(name(20), good.substr(0, good.size() / 2));  // truncated
    std::remove(name(30).c_str());                                // missing
    ReplaySummary sum;
    assert_int_equal(replay(dir.path(), dir.file("out.tum"), sum), 0);
    assert_int_equal(sum.skipped, 3);
    assert_int_equal(sum.frames, w.t.size() - 3);
    assert_int_equal(read_tum(dir.file("out.tum")).size(), w.t.size() - 3);
    // The trajectory still ends where the robot did: the gaps cost little.
    const auto est = read_tum(dir.file("out.tum"));
    const double dist = d.speed * (d.duration_s - d.rest_s);
    assert_true(std::hypot(est.back().x - w.truth.back().x, est.back().y - w.truth.back().y) <
                0.03 * dist);
}

static void test_bad_index_rows_are_reported_with_lines(void**) {
    test::TempDir dir;
    test::DriveSpec d;
    d.duration_s = 0.5;
    test::write_dataset(dir.path(), d);
    const std::string csv = dir.path() + "/mav0/cam0/data.csv";
    std::string text = test::read_file(csv);
    std::istringstream in(text);
    std::string line, out;
    int n = 0;
    while (std::getline(in, line)) {
        ++n;
        if (n == 3) line = "12345";          // short row
        if (n == 5) line = "12x45,foo.jpg";  // non-numeric timestamp
        if (n == 7) line = "1000,back.jpg";  // goes backwards
        out += line + "\n";
    }
    test::write_file(csv, out);
    hal::EurocDataset ds;
    std::string error;
    assert_true(hal::load_euroc(dir.path(), ds, error));
    assert_int_equal(ds.skipped_rows, 3);
    assert_int_equal(ds.problems.size(), 3);
    assert_true(contains(ds.problems[0], "data.csv:3: expected 2 fields, got 1"));
    assert_true(contains(ds.problems[1], "data.csv:5: timestamp is not an integer: '12x45'"));
    assert_true(contains(ds.problems[2], "data.csv:7: timestamp 1000 does not increase"));
    ReplaySummary sum;
    assert_int_equal(replay(dir.path(), dir.file("out.tum"), sum), 0);
    assert_int_equal(sum.bad_rows, 3);
}

static void test_bad_camera_yaml_and_missing_parts(void**) {
    test::TempDir dir;
    test::DriveSpec d;
    d.duration_s = 0.4;
    test::write_dataset(dir.path(), d);
    const std::string yaml = dir.path() + "/mav0/cam0/sensor.yaml";
    const std::string good = test::read_file(yaml);
    hal::EurocDataset ds;
    std::string error;
    // A missing key names the file and the key.
    std::string text = good;
    text.erase(text.find("height_above_floor_m"));
    test::write_file(yaml, text);
    assert_false(hal::load_euroc(dir.path(), ds, error));
    assert_string_equal(error.c_str(), (yaml + ": missing key 'height_above_floor_m'").c_str());
    // A malformed list says what it expected.
    text = good;
    text.replace(text.find("intrinsics: ["), 13, "intrinsics: [400, ");
    test::write_file(yaml, text);
    assert_false(hal::load_euroc(dir.path(), ds, error));
    assert_true(contains(error, "intrinsics: expected a list of 4 numbers"));
    test::write_file(yaml, good);
    // No IMU: loads, says so, and replays vision only.
    std::remove((dir.path() + "/mav0/imu0/data.csv").c_str());
    assert_true(hal::load_euroc(dir.path(), ds, error));
    assert_true(ds.imu.empty());
    assert_true(contains(ds.problems.back(), "no IMU: vision only"));
    ReplaySummary sum;
    assert_int_equal(replay(dir.path(), dir.file("out.tum"), sum), 0);
    assert_true(sum.frames > 30);
    // Not a dataset at all.
    assert_false(hal::load_euroc(dir.file("nothing-here"), ds, error));
    assert_true(contains(error, "nothing-here/mav0/cam0/sensor.yaml: cannot open"));
}

static void test_cli_replay(void**) {
    test::TempDir dir;
    test::DriveSpec d;
    d.duration_s = 0.5;
    test::write_dataset(dir.path(), d);
    dir.write("c.conf", "[imu]\ncalibration_samples = 20\n[scheduler]\nlock_memory = false\n");
    auto r = test::run_suelo("replay " + dir.path() + " --trajectory " + dir.file("o.tum") +
                             " --config " + dir.file("c.conf"));
    assert_int_equal(r.exit_code, 0);
    assert_true(contains(r.output, "frames        45 of 45"));
    assert_true(contains(r.output, "frames/s"));
    assert_true(contains(r.output, "thesis Eq. 6.3"));
    assert_true(contains(r.output, "ms/frame      decode"));
    r = test::run_suelo("replay " + dir.file("missing") + " --trajectory " + dir.file("o.tum"));
    assert_int_equal(r.exit_code, 1);
    assert_true(contains(r.output, "missing/mav0/cam0/sensor.yaml: cannot open"));
    r = test::run_suelo("replay " + dir.path() + " --trajectory /nonexistent-dir/o.tum");
    assert_int_equal(r.exit_code, 1);
    assert_true(contains(r.output, "/nonexistent-dir/o.tum: cannot write"));
}

// The image shift of the patch with top-left (x, y), m pixels square,
// between frames k - 1 and k of a written dataset: its centre on the floor
// from the first pose, seen from the second.
static void true_shift(const test::WrittenDataset& w, int k, int x, int y, int m, double& dx,
                       double& dy) {
    const double u = x + (m - 1) / 2.0, v = y + (m - 1) / 2.0;
    const sim::Pose2 &p0 = w.truth[static_cast<size_t>(k - 1)],
                     &p1 = w.truth[static_cast<size_t>(k)];
    double bx = 0, by = 0, u1 = 0, v1 = 0;
    assert_true(pixel_to_floor(w.camera, u, v, bx, by));
    const double wx = p0.x + std::cos(p0.yaw) * bx - std::sin(p0.yaw) * by;
    const double wy = p0.y + std::sin(p0.yaw) * bx + std::cos(p0.yaw) * by;
    const double c = std::cos(p1.yaw), s = std::sin(p1.yaw);
    const double qx = c * (wx - p1.x) + s * (wy - p1.y), qy = -s * (wx - p1.x) + c * (wy - p1.y);
    assert_true(floor_to_pixel(w.camera, qx, qy, u1, v1));
    dx = u1 - u;
    dy = v1 - v;
}

// The shift the surface's red ring marks (its centre, in cells of the
// +/-r grid drawn 360 px wide from (20, 40)).
static bool marked_shift(const std::string& svg, int r, double& dx, double& dy) {
    const size_t ring = svg.find("fill=\"none\" stroke=\"red\" stroke-width=\"2\"");
    const size_t at = ring == std::string::npos ? ring : svg.rfind("<circle cx=", ring);
    double cx = 0, cy = 0;
    if (at == std::string::npos ||
        std::sscanf(svg.c_str() + at, "<circle cx=\"%lf\" cy=\"%lf\"", &cx, &cy) != 2)
        return false;
    const double cell = 360.0 / (2 * r + 1);
    dx = (cx - 20) / cell - r - 0.5;
    dy = (cy - 40) / cell - r - 0.5;
    return true;
}

// The tool finds and marks where the patch went: the aligner's shift, the
// ring on the heat map and the surface's minimum all at the true shift
// (about 2.3 px a frame forward: the sub-pixel part counts).
static void test_error_surface_tool(void**) {
    test::TempDir dir;
    test::DriveSpec d;
    d.duration_s = 0.5;
    d.speed = 0.0225;
    const test::WrittenDataset w = test::write_dataset(dir.path(), d);
    const int m = 24, radius = 14;  // vo.patch_size, (vo.search_area - m) / 2
    double tx = 0, ty = 0;
    true_shift(w, 35, 100, 80, m, tx, ty);
    std::printf("# true shift %.3f,%.3f px\n", tx, ty);
    auto r0 = test::run_suelo("error-surface " + dir.path() + " --frame 35 --patch 100,80 --out " +
                              dir.file("s.svg"));
    assert_int_equal(r0.exit_code, 0);
    assert_true(contains(r0.output, "top-left 100,80"));
    double ax = 0, ay = 0, mx = 0, my = 0;
    int sx = 0, sy = 0;
    const size_t al = r0.output.find("aligner       ok, shift ");
    assert_true(al != std::string::npos);
    assert_int_equal(
        std::sscanf(r0.output.c_str() + al, "aligner       ok, shift %lf,%lf", &ax, &ay), 2);
    const size_t su = r0.output.find("SSD minimum ");
    assert_true(su != std::string::npos);
    assert_int_equal(
        std::sscanf(r0.output.c_str() + su, "SSD minimum %*f at shift %d,%d", &sx, &sy), 2);
    assert_true(marked_shift(test::read_file(dir.file("s.svg")), radius, mx, my));
    std::printf("# aligner %.3f,%.3f, marked %.3f,%.3f, SSD minimum %d,%d\n", ax, ay, mx, my, sx,
                sy);
    assert_true(std::fabs(ax - tx) < 0.1 && std::fabs(ay - ty) < 0.1);
    assert_true(std::fabs(mx - ax) < 0.01 && std::fabs(my - ay) < 0.01);
    assert_int_equal(sx, std::lround(tx));
    assert_int_equal(sy, std::lround(ty));

    auto r =
        test::run_suelo("error-surface " + dir.path() + " --frame 35 --out " + dir.file("s.svg"));
    assert_int_equal(r.exit_code, 0);
    assert_true(contains(r.output, "selected "));
    r = test::run_suelo("error-surface " + dir.path() + " --frame 9999");
    assert_int_equal(r.exit_code, 1);
    assert_true(contains(r.output, "--frame 9999: the dataset has frames 1..44"));
    r = test::run_suelo("error-surface " + dir.path() + " --frame 3 --patch 2,2");
    assert_int_equal(r.exit_code, 1);
    assert_true(contains(r.output, "must lie inside"));
    r = test::run_suelo("error-surface " + dir.path() + " --frame 3 --patch nope");
    assert_int_equal(r.exit_code, 2);
    // The written datasets have no magnetometer: calibrate-mag says so.
    r = test::run_suelo("calibrate-mag " + dir.path());
    assert_int_equal(r.exit_code, 1);
    assert_true(contains(r.output, "has no mav0/mag0/data.csv"));
}

// Found by fuzzing (tests/fuzz/found/png/huge-text-chunk): libpng allocates
// what a chunk declares before reading it, so a 41-byte frame declaring an
// 828 MB text chunk cost 813 MB. A chunk longer than the bytes that follow
// is refused before libpng sees it.
static void test_png_chunk_longer_than_the_frame_is_refused(void**) {
    const uint8_t
        png[] = {0x89, 'P',  'N',  'G',  '\r', '\n', 0x1a, '\n', 0,    0,  0, 13,
                 'I',  'H',  'D',  'R',  0,    0,    0,    64,   0,    0,  0, 48,
                 8,    0,    0,    0,    0,    0xde, 0xad, 0xbe, 0xef,  // the CRC (not reached)
                 0x31, 0x5a, 0x00, 0x00, 't',  'E',  'X',  't',  'a',  'b'};
    suelo::drivers::PngDecoder dec(64, 48);
    std::vector<uint8_t> grey(64 * 48);
    assert_int_equal(dec.decode(png, sizeof png, grey.data()), -EINVAL);
    assert_true(
        suelo::test::contains(dec.last_error(), "chunk tEXt declares 827981824 bytes, 2 follow"));
    assert_int_equal(dec.corrupt(), 1);
}

static void test_png_frames(void**) {
    test::TempDir dir;
    test::DriveSpec d;
    d.duration_s = 0.6;
    d.png = true;
    const auto w = test::write_dataset(dir.path(), d);
    const std::string first =
        dir.path() + "/mav0/cam0/data/" + std::to_string(std::llround(w.t[15] * 1e9)) + ".png";
    const std::string bytes = test::read_file(first);
    test::write_file(first, bytes.substr(0, bytes.size() / 3));  // truncated PNG
    ReplaySummary sum;
    assert_int_equal(replay(dir.path(), dir.file("out.tum"), sum), 0);
    assert_int_equal(sum.skipped, 1);
    assert_int_equal(sum.frames, w.t.size() - 1);
    const auto est = read_tum(dir.file("out.tum"));
    const double dist = d.speed * (d.duration_s - d.rest_s);
    assert_true(std::hypot(est.back().x - w.truth.back().x, est.back().y - w.truth.back().y) <
                0.02 * dist);
}

static void test_calibrate_mag_saves_the_offset(void**) {
    test::TempDir dir;
    test::DriveSpec d;
    d.duration_s = 1.0;
    d.speed = 0.0;
    d.yaw_rate = 2 * M_PI / 0.6;  // a full turn in place, and some
    d.write_mag = true;
    d.mag_offset[0] = 0.031;
    d.mag_offset[1] = -0.052;
    test::write_dataset(dir.path(), d);
    dir.write("robot.conf", "[fusion]\nmode = vision\n");
    auto r = test::run_suelo("calibrate-mag " + dir.path() + " --config " + dir.file("robot.conf") +
                             " --save");
    assert_int_equal(r.exit_code, 0);
    Config cfg;
    std::vector<ConfigError> errors;
    assert_true(load_config_file(dir.file("robot.conf"), cfg, errors));
    assert_true(std::fabs(cfg.imu.mag_offset_x - 0.031) < 2e-3);
    assert_true(std::fabs(cfg.imu.mag_offset_y + 0.052) < 2e-3);
    assert_true(cfg.imu.mag_offset_z == 0.0);
    assert_string_equal(cfg.fusion.mode.c_str(), "vision");  // the rest of the file is kept
    // Half a turn is not enough, and says so.
    test::TempDir dir2;
    d.yaw_rate = 0.3;
    test::write_dataset(dir2.path(), d);
    r = test::run_suelo("calibrate-mag " + dir2.path());
    assert_int_equal(r.exit_code, 1);
    assert_true(contains(r.output, "turn the robot a full circle"));
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_replay_follows_the_drive),
        cmocka_unit_test(test_replay_is_deterministic),
        cmocka_unit_test(test_camera_outage_in_a_turn_keeps_the_gyro_heading),
        cmocka_unit_test(test_imu_rate_does_not_change_the_heading),
        cmocka_unit_test(test_bad_frames_are_skipped_and_counted),
        cmocka_unit_test(test_bad_index_rows_are_reported_with_lines),
        cmocka_unit_test(test_bad_camera_yaml_and_missing_parts),
        cmocka_unit_test(test_cli_replay),
        cmocka_unit_test(test_error_surface_tool),
        cmocka_unit_test(test_png_frames),
        cmocka_unit_test(test_png_chunk_longer_than_the_frame_is_refused),
        cmocka_unit_test(test_calibrate_mag_saves_the_offset),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
