// The floor map through the replay, on a dataset the test writes: two laps
// of a 6 cm circle. The map closes on the first lap, the map-corrected
// poses of the second stay on the truth, the saved map reads back and
// localizes a second replay, and bad map files and options are refused
// with the reason.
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
}

static void test_bad_maps_refused(void**) {
    const test::TempDir dir;
    const std::string ds = dir.file("ds");
    test::DriveSpec d;
    test::write_dataset(ds, d);
    dir.write("junk.map", "SUELOMAP but not really");
    auto r = test::run_suelo("replay " + ds + " --trajectory " + dir.file("t.tum") + " --map " +
                             dir.file("junk.map"));
    assert_int_equal(r.exit_code, 1);
    assert_true(contains(r.output, "not a usable floor map (checksum mismatch"));
    r = test::run_suelo("replay " + ds + " --trajectory " + dir.file("t.tum") + " --map " +
                        dir.file("none.map"));
    assert_int_equal(r.exit_code, 1);
    assert_true(contains(r.output, "none.map: No such file"));
    r = test::run_suelo("map " + ds);
    assert_int_equal(r.exit_code, 2);
    assert_true(contains(r.output, "--out FLOOR.map is required"));
    r = test::run_suelo("map " + ds + " --out /nonexistent/dir/f.map");
    assert_int_equal(r.exit_code, 1);
    assert_true(contains(r.output, "cannot save the floor map"));
    r = test::run_suelo("sim --laps 0");
    assert_int_equal(r.exit_code, 2);
    assert_true(contains(r.output, "--laps '0' is not a whole number"));
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_map_replay_closes_and_reloads),
        cmocka_unit_test(test_bad_maps_refused),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
