// The dataset loader's and the replay's defences against absurd input:
// camera yaml out of physical range, timestamps out of range or on two
// clocks, IMU rows no sensor can deliver, pauses in a recording, and
// non-finite poses. Each of these used to hang, abort or write a wrong
// trajectory with exit 0.
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "app/replay_runner.h"
#include "dataset/euroc_dataset.h"
#include "firmware/pipeline/pipeline.h"
#include "tests/support/cmocka.h"
#include "tests/support/dataset.h"
#include "tests/support/util.h"

using namespace suelo;
using test::contains;

namespace {

Config test_config() {
    Config cfg;
    cfg.imu.calibration_samples = 20;
    cfg.scheduler.lock_memory = false;
    return cfg;
}

int replay(const std::string& ds, const std::string& out, ReplaySummary& sum) {
    ReplayOptions o;
    o.dataset = ds;
    o.trajectory = out;
    o.quiet = true;
    return run_replay(o, test_config(), sum);
}

// Rewrites a file line by line: edit(lineno, line) returns the new line.
void edit_lines(const std::string& path, const std::function<std::string(int, std::string)>& edit) {
    std::istringstream in(test::read_file(path));
    std::string line, out;
    int n = 0;
    while (std::getline(in, line))
        out += edit(++n, line) + "\n";
    test::write_file(path, out);
}

// Replaces the yaml line that starts with `key` by "key value".
std::string with_key(const std::string& yaml, const std::string& key, const std::string& value) {
    const size_t at = yaml.find(key);
    assert_true(at != std::string::npos);
    const size_t eol = yaml.find('\n', at);
    return yaml.substr(0, at) + key + " " + value + yaml.substr(eol);
}

// All poses of a TUM file; fails on a line that does not parse to finite
// numbers.
std::vector<std::vector<double>> read_tum_rows(const std::string& path) {
    std::vector<std::vector<double>> rows;
    std::ifstream in(path);
    std::string line;
    while (std::getline(in, line)) {
        if (line.empty() || line[0] == '#') continue;
        std::istringstream ss(line);
        std::vector<double> r(8);
        for (double& v : r)
            ss >> v;
        assert_true(static_cast<bool>(ss));
        for (double v : r)
            assert_true(std::isfinite(v));
        rows.push_back(r);
    }
    return rows;
}

long long frame_ns(const test::WrittenDataset& w, size_t k) {
    return std::llround(w.t[k] * 1e9);
}

}  // namespace

static void test_camera_yaml_out_of_range_names_file_key_and_range(void**) {
    test::TempDir dir;
    test::DriveSpec d;
    d.duration_s = 0.2;
    test::write_dataset(dir.path(), d);
    const std::string yaml = dir.path() + "/mav0/cam0/sensor.yaml";
    const std::string good = test::read_file(yaml);
    struct Case {
        const char* key;
        const char* value;
        const char* says;
    } cases[] = {
        {"resolution:", "[1e10, 480]",
         "resolution: [1e+10, 480] out of range (whole numbers, 64..4096 each)"},
        {"resolution:", "[65000, 65000]", "resolution: [65000, 65000] out of range"},
        {"resolution:", "[320.5, 240]", "resolution: [320.5, 240] out of range"},
        {"rate_hz:", "0", "rate_hz: 0 out of range (0 < rate_hz <= 10000)"},
        {"rate_hz:", "-90", "rate_hz: -90 out of range"},
        {"height_above_floor_m:", "1e300",
         "height_above_floor_m: 1e+300 m out of range (0.005..1 m)"},
        {"height_above_floor_m:", "100", "height_above_floor_m: 100 m out of range"},
        {"height_above_floor_m:", "0.001", "height_above_floor_m: 0.001 m out of range"},
        {"intrinsics:", "[1e300, 160, 159.5, 119.5]",
         "intrinsics: fx 1e+300 px out of range (16..16000: 0.05..50 x the width)"},
        {"intrinsics:", "[160, 2, 159.5, 119.5]", "intrinsics: fy 2 px out of range"},
        {"intrinsics:", "[160, 160, 900, 119.5]",
         "intrinsics: principal point (900, 119.5) outside the 320 x 240 image"},
        {"distortion_coefficients:", "[1e10, 0, 0, 0]",
         "distortion_coefficients: k1 1e+10 out of range (|k1|, |k2| <= 10, |p1|, |p2| <= 1)"},
        {"distortion_coefficients:", "[0, 0, 0, -3]", "distortion_coefficients: p2 -3 out of"},
        {"  data:", "[0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]",
         "T_BS: rotation is not orthonormal (R^T R differs from I by more than 1e-3)"},
        {"  data:", "[0, -2, 0, 0, -2, 0, 0, 0, 0, 0, -2, 0, 0, 0, 0, 1]",
         "T_BS: rotation is not orthonormal"},
        {"  data:", "[0, -1.002, 0, 0, -1, 0, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1]",
         "T_BS: rotation is not orthonormal"},
        {"  data:", "[0, 1, 0, 0, 1, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]",
         "T_BS: rotation is a reflection (determinant -1)"},
        {"  data:", "[0, -1, 0, 5, -1, 0, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1]",
         "T_BS: translation out of range (each component within +-1 m)"},
    };
    hal::EurocDataset ds;
    std::string error;
    for (const Case& c : cases) {
        test::write_file(yaml, with_key(good, c.key, c.value));
        error.clear();
        const bool loaded = hal::load_euroc(dir.path(), ds, error);
        std::printf("# %s %s -> %s\n", c.key, c.value, error.c_str());
        assert_false(loaded);
        assert_true(contains(error, yaml + ": " + c.says));
    }
    // Within range (a tilted mount within the tolerance, a wide lens) loads.
    std::string ok = with_key(good, "intrinsics:", "[20, 20, 160, 120]");
    ok = with_key(ok, "  data:", "[0, -1.0004, 0, 0.2, -1, 0, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1]");
    test::write_file(yaml, ok);
    assert_true(hal::load_euroc(dir.path(), ds, error));
    assert_int_equal(ds.width, 320);
    assert_true(ds.camera.fx == 20.0);
    assert_true(ds.camera.t_bc[0] == 0.2);
}

static void test_out_of_range_timestamps_are_reported_per_row(void**) {
    test::TempDir dir;
    test::DriveSpec d;
    d.duration_s = 0.3;
    const auto w = test::write_dataset(dir.path(), d);
    const std::string cam = dir.path() + "/mav0/cam0/data.csv";
    const std::string imu = dir.path() + "/mav0/imu0/data.csv";
    // Line 1 is the header: a negative first frame, an overflowing last one.
    edit_lines(cam, [&](int n, std::string line) -> std::string {
        if (n == 2) return "-5," + std::to_string(frame_ns(w, 0)) + ".jpg";
        if (n == 3) return "4611686018427387904,x.jpg";  // 2^62: every later row "goes back"
        return line;
    });
    edit_lines(imu, [&](int n, std::string line) -> std::string {
        return n == 2 ? "-10000000,0,0,0,0,0,9.8" : line;
    });
    hal::EurocDataset ds;
    std::string error;
    assert_true(hal::load_euroc(dir.path(), ds, error));
    for (const auto& p : ds.problems)
        std::printf("# %s\n", p.c_str());
    assert_int_equal(ds.skipped_rows, 3);
    assert_string_equal(ds.problems[0].c_str(),
                        (cam + ":2: timestamp -5 out of range (0 <= t < 2^62 ns)").c_str());
    assert_string_equal(
        ds.problems[1].c_str(),
        (cam + ":3: timestamp 4611686018427387904 out of range (0 <= t < 2^62 ns)").c_str());
    assert_string_equal(ds.problems[2].c_str(),
                        (imu + ":2: timestamp -10000000 out of range (0 <= t < 2^62 ns)").c_str());
    assert_int_equal(ds.frames.size(), w.t.size() - 2);
    assert_true(ds.frames.front().t == frame_ns(w, 2));
    ReplaySummary sum;
    assert_int_equal(replay(dir.path(), dir.file("out.tum"), sum), 0);
    assert_int_equal(sum.frames, w.t.size() - 2);
    assert_int_equal(read_tum_rows(dir.file("out.tum")).size(), w.t.size() - 2);
}

static void test_timestamps_just_below_the_bound_replay(void**) {
    test::TempDir dir;
    test::DriveSpec d;
    d.duration_s = 0.3;
    const auto w = test::write_dataset(dir.path(), d);
    // Both streams 2^62 - 1 s later: the replay's arithmetic (loop phase,
    // clock offsets, the end plus a second) must not overflow (UBSan).
    const long long shift = (1LL << 62) - 1000000000LL;
    for (const char* f : {"/mav0/cam0/data.csv", "/mav0/imu0/data.csv"})
        edit_lines(dir.path() + f, [&](int, std::string line) -> std::string {
            if (line[0] == '#') return line;
            const size_t comma = line.find(',');
            return std::to_string(std::stoll(line.substr(0, comma)) + shift) + line.substr(comma);
        });
    ReplaySummary sum;
    assert_int_equal(replay(dir.path(), dir.file("out.tum"), sum), 0);
    assert_int_equal(sum.bad_rows, 0);
    assert_int_equal(sum.frames, w.t.size());
    const auto rows = read_tum_rows(dir.file("out.tum"));
    assert_int_equal(rows.size(), w.t.size());
    assert_true(std::fabs(rows.back()[0] -
                          1e-9 * static_cast<double>(shift + frame_ns(w, w.t.size() - 1))) < 1e-3);
}

static void test_absurd_imu_rows_are_skipped_and_poses_stay_finite(void**) {
    test::TempDir dir;
    test::DriveSpec d;
    d.duration_s = 0.6;
    const auto w = test::write_dataset(dir.path(), d);
    const std::string imu = dir.path() + "/mav0/imu0/data.csv";
    edit_lines(imu, [&](int n, std::string line) -> std::string {
        const std::string t = line.substr(0, line.find(','));
        if (n >= 40 && n < 44) return t + ",0,0,1e300,0,0,9.8";  // while driving
        if (n == 45) return t + ",0,0,0.3,0,0,2000";             // 204 g
        if (n == 46) return t + ",150,0,0,0,0,9.8";              // 150 rad/s
        return line;
    });
    hal::EurocDataset ds;
    std::string error;
    assert_true(hal::load_euroc(dir.path(), ds, error));
    assert_int_equal(ds.skipped_rows, 6);
    assert_string_equal(ds.problems[0].c_str(),
                        (imu + ":40: gyro |w| = 1e+300 rad/s out of range (<= 100 rad/s)").c_str());
    assert_string_equal(
        ds.problems[4].c_str(),
        (imu + ":45: accelerometer |a| = 2000 m/s^2 out of range (<= 1000 m/s^2)").c_str());
    assert_true(contains(ds.problems[5], ":46: gyro |w| = 150 rad/s out of range"));
    ReplaySummary sum;
    assert_int_equal(replay(dir.path(), dir.file("out.tum"), sum), 0);
    assert_int_equal(sum.nonfinite_poses, 0);
    const auto rows = read_tum_rows(dir.file("out.tum"));
    assert_int_equal(rows.size(), w.t.size());
    // The few missing samples cost little: the end is where the drive ended.
    const double dist = d.speed * (d.duration_s - d.rest_s);
    assert_true(std::hypot(rows.back()[1] - w.truth.back().x, rows.back()[2] - w.truth.back().y) <
                0.03 * dist);
}

static void test_camera_and_imu_on_different_clocks_are_refused(void**) {
    test::TempDir dir;
    test::DriveSpec d;
    d.duration_s = 0.3;
    test::write_dataset(dir.path(), d);
    const std::string cam = dir.path() + "/mav0/cam0/data.csv";
    edit_lines(cam, [&](int, std::string line) -> std::string {
        if (line[0] == '#') return line;
        const size_t comma = line.find(',');
        return std::to_string(std::stoll(line.substr(0, comma)) + 1700000000000000000LL) +
               line.substr(comma);
    });
    hal::EurocDataset ds;
    std::string error;
    alarm(20);  // the old replay stepped towards 1.7e18 ns for ever
    assert_false(hal::load_euroc(dir.path(), ds, error));
    std::printf("# %s\n", error.c_str());
    const std::string base = dir.path() + "/mav0";
    assert_string_equal(error.c_str(),
                        (base + "/cam0/data.csv and " + base +
                         "/imu0/data.csv: the time ranges do not overlap (camera "
                         "1700000000.005..1700000000.294 s, IMU 0.000..0.320 s, 1.7e+09 s "
                         "apart): are they on different clocks?")
                            .c_str());
    ReplaySummary sum;
    assert_int_equal(replay(dir.path(), dir.file("out.tum"), sum), 1);
    alarm(0);
}

static void test_a_long_pause_in_the_recording_is_crossed_at_once(void**) {
    test::TempDir dir;
    test::DriveSpec d;
    d.duration_s = 0.6;
    const auto w = test::write_dataset(dir.path(), d);
    // Both streams pause for 30 years after 0.45 s (the ranges overlap).
    const long long pause = 1000000000000000000LL, after = 450000000LL;
    for (const char* f : {"/mav0/cam0/data.csv", "/mav0/imu0/data.csv"})
        edit_lines(dir.path() + f, [&](int, std::string line) -> std::string {
            if (line[0] == '#') return line;
            const size_t comma = line.find(',');
            const long long t = std::stoll(line.substr(0, comma));
            return std::to_string(t > after ? t + pause : t) + line.substr(comma);
        });
    alarm(20);  // stepping 100 Hz loops through the pause would take days
    ReplaySummary sum;
    assert_int_equal(replay(dir.path(), dir.file("out.tum"), sum), 0);
    alarm(0);
    assert_int_equal(sum.frames, w.t.size());
    assert_true(sum.wall_s < 10.0);
    const auto rows = read_tum_rows(dir.file("out.tum"));
    assert_int_equal(rows.size(), w.t.size());
    assert_true(rows.back()[0] > 1e9);  // the last pose is after the pause
}

static void test_non_finite_poses_are_not_written(void**) {
    test::TempDir dir;
    FILE* f = std::fopen(dir.file("p.tum").c_str(), "w");
    assert_non_null(f);
    fusion::PoseSample p;
    p.t = 1500000000;
    p.x = 0.25;
    p.qw = 1.0;
    assert_true(write_tum_line(f, p));
    p.qz = NAN;
    assert_false(write_tum_line(f, p));
    p.qz = 0;
    p.y = INFINITY;
    assert_false(write_tum_line(f, p));
    std::fclose(f);
    assert_string_equal(test::read_file(dir.file("p.tum")).c_str(),
                        "1.500000000 0.250000000 0.000000000 0.000000000 0.000000000 "
                        "0.000000000 0.000000000 1.000000000\n");
}

static void test_a_fifo_in_place_of_a_frame_is_skipped_and_named(void**) {
    test::TempDir dir;
    test::DriveSpec d;
    d.duration_s = 0.4;
    const auto w = test::write_dataset(dir.path(), d);
    const std::string fifo =
        dir.path() + "/mav0/cam0/data/" + std::to_string(frame_ns(w, 12)) + ".jpg";
    std::remove(fifo.c_str());
    assert_int_equal(mkfifo(fifo.c_str(), 0644), 0);
    alarm(20);  // the old replay blocked in open() for ever
    ReplaySummary sum;
    assert_int_equal(replay(dir.path(), dir.file("out.tum"), sum), 0);
    alarm(0);
    assert_int_equal(sum.skipped, 1);
    assert_int_equal(sum.frames, w.t.size() - 1);
    assert_int_equal(sum.skipped_files.size(), 1);
    assert_string_equal(sum.skipped_files[0].reason.c_str(), "not a regular file");
    assert_int_equal(sum.skipped_files[0].paths.size(), 1);
    assert_string_equal(sum.skipped_files[0].paths[0].c_str(), fifo.c_str());
}

static void test_every_skipped_frame_is_named_with_its_reason(void**) {
    test::TempDir dir;
    test::DriveSpec d;
    d.duration_s = 0.5;
    const auto w = test::write_dataset(dir.path(), d);
    auto name = [&](size_t k) {
        return dir.path() + "/mav0/cam0/data/" + std::to_string(frame_ns(w, k)) + ".jpg";
    };
    // Twelve truncated frames, two of random bytes, one missing.
    for (size_t k = 10; k < 22; ++k) {
        const std::string good = test::read_file(name(k));
        test::write_file(name(k), good.substr(0, good.size() / 3));
    }
    std::string noise(3000, '\0');
    uint32_t x = 12345;
    for (char& c : noise) {
        x = x * 1103515245u + 12345u;
        c = static_cast<char>(x >> 24);
    }
    test::write_file(name(30), noise);
    test::write_file(name(31), noise.substr(7));
    std::remove(name(35).c_str());
    ReplaySummary sum;
    assert_int_equal(replay(dir.path(), dir.file("out.tum"), sum), 0);
    assert_int_equal(sum.skipped, 15);
    size_t named = 0;
    for (const auto& g : sum.skipped_files) {
        std::printf("# %s: %zu\n", g.reason.c_str(), g.paths.size());
        named += g.paths.size();
    }
    assert_int_equal(named, 15);
    assert_int_equal(sum.skipped_unnamed, 0);
    // In dataset order: the truncated ones first, all with one reason.
    const SkippedFiles& trunc = sum.skipped_files.front();
    assert_int_equal(trunc.paths.size(), 12);
    for (size_t i = 0; i < 12; ++i)
        assert_string_equal(trunc.paths[i].c_str(), name(10 + i).c_str());
    const SkippedFiles& missing = sum.skipped_files.back();
    assert_string_equal(missing.reason.c_str(), "No such file or directory");
    assert_string_equal(missing.paths[0].c_str(), name(35).c_str());
    // Each noise frame is named, whatever the decoder made of it.
    bool saw30 = false, saw31 = false;
    for (const auto& g : sum.skipped_files)
        for (const auto& p : g.paths) {
            saw30 = saw30 || p == name(30);
            saw31 = saw31 || p == name(31);
        }
    assert_true(saw30 && saw31);
    // The summary lists them: first ten per reason and a count.
    char* text = nullptr;
    size_t len = 0;
    FILE* mem = open_memstream(&text, &len);
    print_replay_summary(sum, mem);
    std::fclose(mem);
    const std::string out(text, len);
    std::free(text);
    std::printf("%s", out.c_str());
    assert_true(contains(
        out, "skipped       12 frames: " + trunc.reason + "\n                " + name(10) + "\n"));
    assert_true(
        contains(out, "                " + name(19) + "\n                ... and 2 more\n"));
    assert_false(contains(out, name(20)));
    assert_true(contains(out, "skipped       1 frame: No such file or directory\n                " +
                                  name(35) + "\n"));
}

// Issue 24 item 5: dataset files were read without a bound (/dev/zero as
// imu0/data.csv grew to 8.4 GB), a FIFO as cam0/data.csv blocked for ever,
// a 300 MB yaml line was taken; a ground truth row at 1e6 m scored 0 %.
static void test_dataset_files_are_bounded_and_never_waited_on(void**) {
    test::TempDir dir;
    test::DriveSpec d;
    d.duration_s = 0.4;
    d.write_groundtruth = true;
    test::write_dataset(dir.path(), d);
    const std::string base = dir.path() + "/mav0/";
    auto refused = [&](const std::string& file, const std::string& why) {
        hal::EurocDataset ds;
        std::string error;
        alarm(20);
        const bool loaded = hal::load_euroc(dir.path(), ds, error);
        alarm(0);
        if (loaded || !contains(error, base + file + ": " + why))
            std::printf("# %s: %s\n", file.c_str(), error.c_str());
        assert_false(loaded);
        assert_true(contains(error, base + file + ": " + why));
    };
    for (const char* file : {"imu0/data.csv", "cam0/sensor.yaml", "cam0/data.csv",
                             "state_groundtruth_estimate0/data.csv"}) {
        const std::string path = base + file, keep = path + ".keep";
        assert_int_equal(std::rename(path.c_str(), keep.c_str()), 0);
        assert_int_equal(symlink("/dev/zero", path.c_str()), 0);
        refused(file, "not a regular file (a character device)");
        std::remove(path.c_str());
        assert_int_equal(mkfifo(path.c_str(), 0600), 0);
        refused(file, "not a regular file (a FIFO)");
        std::remove(path.c_str());
        assert_int_equal(std::rename(keep.c_str(), path.c_str()), 0);
    }
    const std::string yaml = base + "cam0/sensor.yaml";
    const std::string good = test::read_file(yaml);
    assert_int_equal(truncate(yaml.c_str(), off_t{20} << 30), 0);  // sparse
    refused("cam0/sensor.yaml", "too large for a camera file (21474836480 bytes");
    test::write_file(yaml, good + "note: " + std::string(5000, 'x') + "\n");
    refused("cam0/sensor.yaml:13", "a line over 4096 bytes (the limit for a camera file)");
    test::write_file(yaml, good);
    const std::string gt = base + "state_groundtruth_estimate0/data.csv";
    edit_lines(gt, [](int n, std::string line) {
        if (n != 5) return line;
        const size_t a = line.find(',') + 1, b = line.find(',', a);
        return line.replace(a, b - a, "1000000");  // p_x
    });
    hal::EurocDataset ds;
    std::string error;
    assert_true(hal::load_euroc(dir.path(), ds, error));
    bool named = false;
    for (const std::string& p : ds.problems)
        named |= contains(p, gt + ":5: ") && contains(p, "m out of range (within 1000 m");
    assert_true(named);
}

// Junk rows are listed up to a bound and counted beyond it: 100 MB of them
// grew the list to 5 GB. An IMU file without a sample says so.
static void test_junk_rows_are_counted_not_kept_and_an_empty_imu_is_named(void**) {
    test::TempDir dir;
    test::DriveSpec d;
    d.duration_s = 0.4;
    test::write_dataset(dir.path(), d);
    const std::string imu = dir.path() + "/mav0/imu0/data.csv";
    const std::string good = test::read_file(imu);
    std::string junk;
    for (int i = 0; i < 5000; ++i)
        junk += "x\n";
    test::write_file(imu, good + junk);
    hal::EurocDataset ds;
    std::string error;
    assert_true(hal::load_euroc(dir.path(), ds, error));
    assert_int_equal(ds.skipped_rows, 5000);
    assert_int_equal(ds.problems.size(), hal::EurocDataset::kMaxListedProblems);
    assert_int_equal(ds.problems_not_listed, 5000 - hal::EurocDataset::kMaxListedProblems);
    test::write_file(imu, "#timestamp [ns],w_x,w_y,w_z,a_x,a_y,a_z\n");
    hal::EurocDataset empty;
    assert_true(hal::load_euroc(dir.path(), empty, error));
    assert_true(empty.imu.empty());
    bool named = false;
    for (const std::string& p : empty.problems)
        named |= contains(p, "imu0/data.csv: no IMU samples in it (no IMU: vision only)");
    assert_true(named);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_camera_yaml_out_of_range_names_file_key_and_range),
        cmocka_unit_test(test_out_of_range_timestamps_are_reported_per_row),
        cmocka_unit_test(test_timestamps_just_below_the_bound_replay),
        cmocka_unit_test(test_absurd_imu_rows_are_skipped_and_poses_stay_finite),
        cmocka_unit_test(test_camera_and_imu_on_different_clocks_are_refused),
        cmocka_unit_test(test_a_long_pause_in_the_recording_is_crossed_at_once),
        cmocka_unit_test(test_non_finite_poses_are_not_written),
        cmocka_unit_test(test_a_fifo_in_place_of_a_frame_is_skipped_and_named),
        cmocka_unit_test(test_every_skipped_frame_is_named_with_its_reason),
        cmocka_unit_test(test_dataset_files_are_bounded_and_never_waited_on),
        cmocka_unit_test(test_junk_rows_are_counted_not_kept_and_an_empty_imu_is_named),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
