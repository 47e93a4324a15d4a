// The floor map through the replay, on a dataset the test writes: two laps
// of a 6 cm circle. The map closes on the first lap, the map-corrected
// poses of the second stay on the truth, the saved map reads back and
// localizes a second replay, and bad map files and options are refused
// with the reason.
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "app/replay_runner.h"
#include "map/map_file.h"
#include "tests/support/cmocka.h"
#include "tests/support/dataset.h"
#include "tests/support/util.h"

using namespace suelo;
using test::contains;

namespace {

struct TumXY {
    double t, x, y;
};

std::vector<TumXY> read_tum(const std::string& path) {
    std::vector<TumXY> out;
    std::ifstream in(path);
    std::string line;
    while (std::getline(in, line)) {
        if (line.empty() || line[0] == '#') continue;
        std::istringstream ss(line);
        TumXY p{};
        ss >> p.t >> p.x >> p.y;
        out.push_back(p);
    }
    return out;
}

test::DriveSpec two_laps() {
    test::DriveSpec d;
    d.fps = 45;
    d.speed = 0.03;
    d.yaw_rate = 1.0;  // a 3 cm radius: a lap in 6.3 s
    d.duration_s = 0.3 + 2 * 2 * M_PI + 0.2;
    // A floor grid big enough to search the map from an unknown start
    // (90 cells of 0.4 mm; 320 x 240 gives 60, too few).
    d.width = 480;
    d.height = 360;
    return d;
}

Config map_config() {
    Config cfg;
    cfg.imu.calibration_samples = 20;
    cfg.scheduler.lock_memory = false;
    cfg.map.recent_s = 3.0;
    return cfg;
}

// Worst position error over the second lap, mm.
double worst_second_lap_mm(const std::vector<TumXY>& est, const test::WrittenDataset& w,
                           double lap_s) {
    double worst = 0;
    size_t j = 0;
    for (const TumXY& p : est) {
        while (j < w.t.size() && w.t[j] < p.t - 1e-6)
            ++j;
        if (j == w.t.size() || std::fabs(w.t[j] - p.t) > 1e-6 || p.t < w.t[0] + 0.3 + lap_s + 0.5)
            continue;
        worst = std::max(worst, std::hypot(p.x - w.truth[j].x, p.y - w.truth[j].y));
    }
    return 1e3 * worst;
}

// Worst position error of the poses from t_from on, mm.
double worst_after_mm(const std::vector<TumXY>& est, const test::WrittenDataset& w, double t_from) {
    double worst = 0;
    size_t j = 0;
    for (const TumXY& p : est) {
        while (j < w.t.size() && w.t[j] < p.t - 1e-6)
            ++j;
        if (j == w.t.size() || std::fabs(w.t[j] - p.t) > 1e-6 || p.t < t_from) continue;
        worst = std::max(worst, std::hypot(p.x - w.truth[j].x, p.y - w.truth[j].y));
    }
    return 1e3 * worst;
}

}  // namespace

static void test_map_replay_closes_and_reloads(void**) {
    const test::TempDir dir;
    const std::string ds = dir.file("ds");
    const test::DriveSpec d = two_laps();
    const test::WrittenDataset w = test::write_dataset(ds, d);
    ReplayOptions o;
    o.dataset = ds;
    o.trajectory = dir.file("odo.tum");
    o.quiet = true;
    o.map.out = dir.file("floor.map");
    o.map.trajectory = dir.file("map.tum");
    ReplaySummary sum;
    assert_int_equal(run_replay(o, map_config(), sum), 0);
    assert_true(sum.mapped);
    const map::MapStats& m = sum.map.worker.map;
    const double lap_s = 2 * M_PI / d.yaw_rate;
    const double odo = worst_second_lap_mm(read_tum(o.trajectory), w, lap_s);
    const double mapped = worst_second_lap_mm(read_tum(o.map.trajectory), w, lap_s);
    std::printf(
        "# %zu keyframes, %llu of %llu closures; second lap worst: odometry %.3f mm, "
        "map %.3f mm\n",
        m.keyframes, static_cast<unsigned long long>(m.accepted),
        static_cast<unsigned long long>(m.attempts), odo, mapped);
    assert_true(m.accepted > 10);
    assert_true(m.keyframes > 5 && m.keyframes < 60);  // the second lap adds few
    assert_true(sum.map.dropped == 0);                 // in step: nothing dropped
    assert_true(mapped <= odo + 0.05);
    map::SavedMap saved;
    std::string error;
    assert_int_equal(map::load_map(o.map.out, saved, error), 0);
    assert_int_equal(saved.keyframes.size(), m.keyframes);

    // Localizing in the saved map: closures from the first frames over it.
    ReplayOptions again = o;
    again.map.out.clear();
    again.map.in = o.map.out;
    again.map.trajectory = dir.file("map2.tum");
    ReplaySummary sum2;
    assert_int_equal(run_replay(again, map_config(), sum2), 0);
    std::printf("# in the saved map: %llu closures\n",
                static_cast<unsigned long long>(sum2.map.worker.map.accepted));
    assert_true(sum2.map.worker.map.accepted > m.accepted);  // both laps close now

    // Put down somewhere on the mapped floor (the replay from 1.4 s into
    // the second lap: its odometry starts at zero there), the start unknown:
    // it finds where it is within a second and stays on the truth. Vision
    // only: the IMU would take the turn rate at the cut for its gyro bias
    // (it calibrates on the first samples, as a robot put down stands still).
    ReplayOptions lost = again;
    lost.from_s = 0.3 + lap_s + 1.4;
    lost.vision_only = true;
    lost.map.trajectory = dir.file("map3.tum");
    Config unknown = map_config();
    unknown.map.start = "unknown";
    ReplaySummary sum3;
    assert_int_equal(run_replay(lost, unknown, sum3), 0);
    const map::MapStats& m3 = sum3.map.worker.map;
    const std::vector<TumXY> odo3 = read_tum(lost.trajectory), map3 = read_tum(lost.map.trajectory);
    assert_true(!odo3.empty() && !map3.empty());
    const double first_s = map3.front().t - odo3.front().t;
    const double after = worst_after_mm(map3, w, map3.front().t);
    std::printf(
        "# unknown start: map pose after %.2f s (%llu searches, %llu found, %llu "
        "refuted), then within %.3f mm; the odometry starts %.1f mm from zero\n",
        first_s, static_cast<unsigned long long>(m3.searches),
        static_cast<unsigned long long>(m3.found), static_cast<unsigned long long>(m3.refuted),
        after, 1e3 * std::hypot(odo3.front().x, odo3.front().y));
    assert_int_equal(m3.localized, 1);
    assert_true(first_s > 0 && first_s < 1.0);
    assert_true(after < 0.3);
    assert_true(std::hypot(odo3.front().x, odo3.front().y) < 1e-3);  // it did not know
}

static void test_bad_maps_refused(void**) {
    const test::TempDir dir;
    const std::string ds = dir.file("ds");
    test::DriveSpec d;
    test::write_dataset(ds, d);
    dir.write("junk.map",
              "SUELOMAP but not really, and long enough to hold a header and a checksum");
    auto r = test::run_suelo("replay " + ds + " --trajectory " + dir.file("t.tum") + " --map " +
                             dir.file("junk.map"));
    assert_int_equal(r.exit_code, 1);
    assert_true(contains(r.output, "not a usable floor map (checksum mismatch"));
    r = test::run_suelo("replay " + ds + " --trajectory " + dir.file("t.tum") + " --map " +
                        dir.file("none.map"));
    assert_int_equal(r.exit_code, 1);
    assert_true(contains(r.output, "none.map: cannot open: No such file"));
    // A map that cannot be loaded leaves an existing trajectory as it was.
    dir.write("keep.tum", "# an earlier run\n1 0 0 0 0 0 0 1\n");
    r = test::run_suelo("replay " + ds + " --trajectory " + dir.file("keep.tum") + " --map " +
                        dir.file("none.map"));
    assert_int_equal(r.exit_code, 1);
    assert_true(test::read_file(dir.file("keep.tum")) == "# an earlier run\n1 0 0 0 0 0 0 1\n");
    r = test::run_suelo("replay " + ds + " --trajectory " + dir.file("t.tum") + " --map /dev/zero");
    assert_int_equal(r.exit_code, 1);
    assert_true(contains(r.output, "/dev/zero: not a regular file"));
    r = test::run_suelo("replay " + ds + " --trajectory " + dir.file("same") + " --map-out " +
                        dir.file("same"));
    assert_int_equal(r.exit_code, 2);
    assert_true(contains(r.output, "--trajectory and --map-out are the same file"));
    r = test::run_suelo("map " + ds);
    assert_int_equal(r.exit_code, 2);
    assert_true(contains(r.output, "--out FLOOR.map is required"));
    r = test::run_suelo("map " + ds + " --out /nonexistent/dir/f.map");
    assert_int_equal(r.exit_code, 1);  // before the run, not after it
    assert_true(contains(r.output,
                         "--out /nonexistent/dir/f.map: cannot write: its directory "
                         "/nonexistent/dir: No such file"));
    assert_false(contains(r.output, "frames "));
    r = test::run_suelo("replay " + ds + " --trajectory " + dir.file("t.tum") + " --from 1000");
    assert_int_equal(r.exit_code, 1);
    assert_true(
        contains(r.output, "from 1000 s leaves fewer than two frames (the recording lasts"));
    r = test::run_suelo("replay " + ds + " --trajectory " + dir.file("t.tum") + " --from 1e300");
    assert_int_equal(r.exit_code, 1);  // no overflow: past the end
    assert_true(contains(r.output, "leaves fewer than two frames"));
    r = test::run_suelo("replay " + ds + " --trajectory " + dir.file("t.tum") + " --until 1e300");
    assert_int_equal(r.exit_code, 0);  // to the end
    r = test::run_suelo("map " + ds + " --out " + dir.file("f.map") + " --from 2 --until 1");
    assert_int_equal(r.exit_code, 2);
    assert_true(contains(r.output, "--until '1' is not after --from"));
    r = test::run_suelo("replay " + ds + " --trajectory " + dir.file("t.tum") + " --from 0.0");
    assert_int_equal(r.exit_code, 0);  // 0 in any spelling: from the start
    r = test::run_suelo("replay " + ds + " --trajectory " + dir.file("t.tum") + " --from -1");
    assert_int_equal(r.exit_code, 2);
    assert_true(contains(r.output, "--from '-1' is not a number of seconds, 0 or more"));
    // A window too short for two keyframes is not saved (--map refused such
    // a file after it was written).
    r = test::run_suelo("map " + ds + " --out " + dir.file("tiny.map") +
                        " --from 0.5 --until 0.56");
    assert_int_equal(r.exit_code, 1);
    assert_true(contains(r.output, "suelo map: "));  // its own name, not replay's
    assert_false(contains(r.output, "suelo replay"));
    assert_true(contains(r.output, "not saved: "));
    assert_true(contains(r.output, "localizing in a map needs at least two"));
    assert_int_not_equal(access(dir.file("tiny.map").c_str(), F_OK), 0);
    // 320 x 240: too small a floor grid to search a map from an unknown start.
    r = test::run_suelo("map " + ds + " --out " + dir.file("small.map"));
    assert_int_equal(r.exit_code, 0);
    dir.write("unknown.ini", "[map]\nstart = unknown\n");
    r = test::run_suelo("replay " + ds + " --trajectory " + dir.file("t.tum") + " --map " +
                        dir.file("small.map") + " --config " + dir.file("unknown.ini"));
    assert_int_equal(r.exit_code, 1);
    assert_true(contains(r.output,
                         "map.start = unknown: the camera's floor grid (60 cells a side) "
                         "is too small to search the map (at least 68)"));
    r = test::run_suelo("sim --laps 0");
    assert_int_equal(r.exit_code, 2);
    assert_true(contains(r.output, "--laps '0' is not a whole number"));
}

// --from / --until replay a window of the recording: its frames only, the
// odometry starting at zero at the window's start.
static void test_replay_window(void**) {
    const test::TempDir dir;
    const std::string ds = dir.file("ds");
    test::DriveSpec d;  // 90 fps, 2 cm/s after 0.3 s
    d.duration_s = 3.0;
    d.write_groundtruth = true;
    test::write_dataset(ds, d);
    ReplayOptions o;
    o.dataset = ds;
    o.trajectory = dir.file("w.tum");
    o.quiet = true;
    o.from_s = 1.0;
    o.until_s = 2.0;
    o.map.out = dir.file("w.map");
    ReplaySummary sum;
    assert_int_equal(run_replay(o, map_config(), sum), 0);
    std::printf("# window 1-2 s: %llu of the recording's frames, %.1f mm driven by the truth\n",
                static_cast<unsigned long long>(sum.frames_in_dataset), 1e3 * sum.map.travelled_m);
    // The map's "per metre driven": the window's 2 cm, not the whole truth's 5.4.
    assert_true(std::fabs(sum.map.travelled_m - 0.02) < 0.002);
    assert_true(sum.frames_in_dataset >= 89 && sum.frames_in_dataset <= 91);
    const std::vector<TumXY> est = read_tum(o.trajectory);
    assert_true(!est.empty());
    assert_true(est.front().t >= 1.0 && est.back().t <= 2.01);
    assert_true(std::hypot(est.front().x, est.front().y) < 1e-3);
}

// Issue 24 item 4: --map-out renamed over a FIFO or a character device, and
// a directory was refused only after the whole run; '' printed a map line.
static void test_map_out_that_is_no_file_is_refused_before_the_run(void**) {
    const test::TempDir dir;
    const std::string ds = dir.file("ds");
    test::DriveSpec d;
    test::write_dataset(ds, d);
    const std::string fifo = dir.file("fifo");
    assert_int_equal(mkfifo(fifo.c_str(), 0600), 0);
    for (const std::string& out : {fifo, dir.path(), std::string("/dev/null")}) {
        const auto r = test::run_suelo("replay " + ds + " --trajectory " + dir.file("t.tum") +
                                       " --map-out " + out);
        if (r.exit_code != 1) std::printf("%s", r.output.c_str());
        assert_int_equal(r.exit_code, 1);
        assert_true(contains(r.output, out + ": cannot write: a"));
        assert_false(contains(r.output, "frames "));  // before the run
        assert_true(test::read_file(dir.file("t.tum")).empty());
    }
    struct stat st {};
    assert_int_equal(lstat(fifo.c_str(), &st), 0);
    assert_true(S_ISFIFO(st.st_mode));
    assert_int_equal(stat("/dev/null", &st), 0);
    assert_true(S_ISCHR(st.st_mode));
    auto r = test::run_suelo("map " + ds + " --out " + fifo);
    assert_int_equal(r.exit_code, 1);
    assert_true(contains(r.output, "suelo map: --out " + fifo + ": cannot write: a FIFO"));
    r = test::run_suelo("replay " + ds + " --trajectory " + dir.file("t.tum") + " --map-out ''");
    assert_int_equal(r.exit_code, 2);
    assert_true(contains(r.output, "--map-out: an empty path"));
    assert_false(contains(r.output, "floor map"));
    r = test::run_suelo("sim --duration 0.1 --plot " + fifo);
    assert_int_equal(r.exit_code, 1);
    assert_true(contains(r.output, "--plot " + fifo + ": cannot write: a FIFO"));
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_map_replay_closes_and_reloads),
        cmocka_unit_test(test_bad_maps_refused),
        cmocka_unit_test(test_replay_window),
        cmocka_unit_test(test_map_out_that_is_no_file_is_refused_before_the_run),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
