// suelo sweep: the grid (--set axes crossed into cells, the refused ones
// skipped with the reason), the parallel child processes (a failing or
// crashing job reported, not dropped), and a whole sweep on a small circuit
// the simulator records here: the tables, the best cell, sweep.csv.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "app/laptop/parallel_jobs.h"
#include "app/laptop/sim_runner.h"
#include "app/laptop/sweep.h"
#include "app/laptop/sweep_grid.h"
#include "app/laptop/sweep_report.h"
#include "firmware/config/config.h"
#include "tests/support/cmocka.h"
#include "tests/support/dataset.h"
#include "tests/support/util.h"

using namespace suelo;

namespace {

// A quarter of the camera's resolution, as test_sim's whole-firmware runs.
Config small_config() {
    Config cfg;
    std::vector<ConfigError> errors;
    const bool ok = load_config_string(
        "[camera]\nwidth = 320\nheight = 240\nfx = 210\nfy = 210\ncx = 159.5\ncy = 119.5\n"
        "[vo]\nmax_patches = 32\n[telemetry]\nudp_peer =\nudp_bind = 127.0.0.1:0\n[sim]\n"
        "texture_size = 2048\ntexel_mm = 0.2\nfeature_mm = 0.8\nroute_turn_rate_dps = 90\n",
        "test", cfg, errors);
    assert_true(ok);
    return cfg;
}

SweepAxis axis(const std::string& arg) {
    SweepAxis a;
    const std::string why = parse_sweep_axis(arg, a);
    if (!why.empty()) std::printf("# %s: %s\n", arg.c_str(), why.c_str());
    assert_true(why.empty());
    return a;
}

std::string parse_error(const std::string& arg) {
    SweepAxis a;
    return parse_sweep_axis(arg, a);
}

std::vector<std::string> lines_of(const std::string& text) {
    std::vector<std::string> lines;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);)
        lines.push_back(line);
    return lines;
}

size_t count_of(const std::string& text, const std::string& what) {
    size_t n = 0;
    for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1))
        ++n;
    return n;
}

}  // namespace

static void test_axes_parse_and_refuse_what_the_config_refuses(void**) {
    const SweepAxis one = axis("vo.patch_size=16,24,32");
    assert_int_equal(one.keys.size(), 1);
    assert_int_equal(one.steps.size(), 3);
    assert_string_equal(one.steps[2][0].c_str(), "32");
    const SweepAxis tied = axis("vo.patch_size:vo.search_area=32:60,40:60");
    assert_int_equal(tied.keys.size(), 2);
    assert_string_equal(tied.steps[1][1].c_str(), "60");
    axis("vo.motion_model=se2,mean");  // a choice key sweeps as well as a number

    assert_true(test::contains(parse_error("vo.nope=1,2"), "'vo.nope' is not a configuration key"));
    assert_true(test::contains(parse_error("vo.patch_size=16,abc"),
                               "--set vo.patch_size: not an integer: 'abc'"));
    assert_true(test::contains(parse_error("vo.patch_size=4"), "out of range"));
    assert_true(test::contains(parse_error("vo.motion_model=se3"), "is not one of se2|mean"));
    assert_true(
        test::contains(parse_error("vo.patch_size:vo.search_area=32:60,40"), "has 1 values for 2"));
    assert_true(test::contains(parse_error("vo.patch_size"), "is not KEY=V1,V2"));
    assert_true(
        test::contains(check_sweep_axes({one, tied}), "vo.patch_size is set by two --set options"));
}

static void test_cells_cross_the_axes_first_fastest_and_keep_the_refused(void**) {
    const std::vector<SweepAxis> axes = {axis("vo.patch_size=16,24,52"),
                                         axis("vo.search_area=40,52")};
    const std::vector<SweepCell> cells = sweep_cells(Config{}, axes);
    assert_int_equal(cells.size(), 6);
    const char* expect[6][2] = {{"16", "40"}, {"24", "40"}, {"52", "40"},
                                {"16", "52"}, {"24", "52"}, {"52", "52"}};
    for (size_t k = 0; k < cells.size(); ++k) {
        assert_string_equal(cells[k].values[0].c_str(), expect[k][0]);
        assert_string_equal(cells[k].values[1].c_str(), expect[k][1]);
    }
    assert_int_equal(cells[1].cfg.vo.patch_size, 24);
    assert_int_equal(cells[1].cfg.vo.search_area, 40);
    assert_true(cells[1].skipped.empty());
    for (size_t k : {2, 5})  // search area not larger than the patch (Eq. 5.3)
        assert_true(test::contains(cells[k].skipped, "vo.search_area: must be larger"));
    assert_int_equal(axis_step(axes, 1, 4), 1);
    assert_string_equal(describe_cell(sweep_keys(axes), cells[3]).c_str(),
                        "vo.patch_size=16 vo.search_area=52");

    // Without --set: the thesis's patch/area pairs and suelo's, x three Theta.
    const std::vector<SweepCell> thesis = sweep_cells(Config{}, default_sweep_axes());
    assert_int_equal(thesis.size(), 12);
    assert_int_equal(thesis[1].cfg.vo.patch_size, 32);
    assert_int_equal(thesis[1].cfg.vo.search_area, 60);
    assert_int_equal(thesis[11].cfg.vo.min_edge_pixels, 24);
}

static void test_jobs_that_fail_or_crash_are_reported(void**) {
    std::vector<JobOutcome> got(4);
    std::vector<int> done_order;
    const int r = run_parallel_jobs(
        4, 2,
        [](size_t k, std::string& result) {
            if (k == 1) return false;                 // a job that fails
            if (k == 2) ::kill(::getpid(), SIGKILL);  // one that dies
            result = "result " + std::to_string(k * 10);
            return true;
        },
        [&](size_t k, const JobOutcome& o) {
            got[k] = o;
            done_order.push_back(static_cast<int>(k));
        });
    assert_int_equal(r, 0);
    assert_int_equal(done_order.size(), 4);  // each reported once
    assert_true(got[0].ok);
    assert_string_equal(got[0].result.c_str(), "result 0");
    assert_string_equal(got[3].result.c_str(), "result 30");
    assert_false(got[1].ok);
    assert_string_equal(got[1].why.c_str(), "exit status 1");
    assert_false(got[2].ok);
    assert_true(test::contains(got[2].why, "killed by signal 9"));
}

// A grid of more than kMaxSweepReplays replays is refused before any cell
// is made (161 k cells took 100 s before the first replay).
static void test_a_grid_too_large_is_refused_before_planning(void**) {
    const SweepAxis a = axis("vo.patch_size=16,18,20,22,24,26,28,30,32,34");
    const SweepAxis b = axis("vo.search_area=60,62,64,66,68,70,72,74,76,78");
    const SweepAxis c = axis("vo.max_patches=8,10,12,14,16,18,20,22,24,26");
    assert_true(grid_within_bounds({a, b}, 5));            // 500 replays
    assert_true(grid_within_bounds({a, b, c}, 5));         // 5000: the bound
    assert_false(grid_within_bounds({a, b, c}, 6));        // 6000
    assert_false(grid_within_bounds({a, b, c, c, c}, 1));  // 10^5, not multiplied out to overflow
}

// Running or sleeping: not gone, nor a zombie nobody reaped (init in a
// container may not).
bool alive(pid_t pid) {
    std::FILE* f = std::fopen(("/proc/" + std::to_string(pid) + "/stat").c_str(), "r");
    if (!f) return false;
    char state = 'Z';
    const int n = std::fscanf(f, "%*d (%*[^)]) %c", &state);
    std::fclose(f);
    return n == 1 && state != 'Z' && state != 'X';
}

// A killed sweep leaves no replay running: each job dies with its parent
// (SIGKILL included), where they used to go on for minutes.
static void test_jobs_die_with_a_killed_parent(void**) {
    int pids[2];
    assert_int_equal(::pipe(pids), 0);
    const pid_t parent = ::fork();
    assert_true(parent >= 0);
    if (parent == 0) {
        ::close(pids[0]);
        run_parallel_jobs(
            2, 2,
            [&](size_t, std::string&) {
                const pid_t me = ::getpid();
                if (::write(pids[1], &me, sizeof me) != sizeof me) ::_exit(2);
                ::pause();  // a replay that takes long
                return true;
            },
            [](size_t, const JobOutcome&) {});
        ::_exit(0);
    }
    ::close(pids[1]);
    pid_t job[2];
    for (pid_t& j : job)
        assert_int_equal(::read(pids[0], &j, sizeof j), static_cast<ssize_t>(sizeof j));
    ::close(pids[0]);
    ::kill(parent, SIGKILL);
    ::waitpid(parent, nullptr, 0);
    for (pid_t j : job) {
        bool gone = false;
        for (int k = 0; k < 200 && !gone; ++k) {  // up to 2 s for the kernel to deliver it
            gone = !alive(j);
            if (!gone) ::usleep(10000);
        }
        assert_true(gone);
    }
}

static void test_a_sweep_of_a_recorded_circuit(void**) {
    test::TempDir dir;
    // A 3 cm right triangle driven on the robot's own estimate, recorded.
    test::write_file(dir.file("tri.txt"), "0.03 0\n0.03 0.03\n0 0\n");
    const Config base = small_config();
    SimOptions so;
    so.route = dir.file("tri.txt");
    so.record = dir.file("rec");
    so.quiet = true;
    SimSummary sim;
    assert_int_equal(run_sim(so, base, sim), 0);

    // Patch 16, 24 (the base) and 52 (not smaller than the 52 px area).
    SweepOptions opt;
    opt.datasets = {so.record};
    opt.axes = {axis("vo.patch_size=16,24,52")};
    opt.jobs = 2;
    opt.out = dir.file("out");
    opt.quiet = true;
    SweepReport rep;
    assert_int_equal(run_sweep(opt, base, rep), 0);
    assert_true(rep.ran);
    assert_int_equal(rep.cells.size(), 3);
    assert_int_equal(rep.failed, 0);
    assert_int_equal(rep.base_cell, 1);
    const auto& res = rep.results[0];
    for (int k : {0, 1}) {
        assert_int_equal(static_cast<int>(res[k].status), static_cast<int>(CellStatus::kOk));
        assert_true(res[k].n.from_truth);  // sim --record wrote the truth
        assert_int_equal(res[k].n.frames, sim.frames);
        assert_float_equal(res[k].n.distance_m, sim.distance_m, 0.002);
        assert_true(res[k].n.loop_error_pct > 0 && res[k].n.loop_error_pct < 2.0);
        assert_true(res[k].n.fps > 0 && res[k].n.realtime_ratio > 0);
    }
    // The base cell replays what the simulator ran: the same end gap.
    assert_float_equal(res[1].n.end_gap_mm, sim.end_gap_mm, 1e-3);
    // Without --out no trajectory is kept, and nothing fails for it (the
    // replays were handed /dev/null, which an output may no longer be).
    SweepOptions bare = opt;
    bare.out.clear();
    bare.axes = {axis("vo.patch_size=24")};
    SweepReport bare_rep;
    assert_int_equal(run_sweep(bare, base, bare_rep), 0);
    assert_int_equal(bare_rep.failed, 0);
    assert_float_equal(bare_rep.results[0][0].n.end_gap_mm, sim.end_gap_mm, 1e-3);
    assert_int_equal(static_cast<int>(res[2].status), static_cast<int>(CellStatus::kSkipped));
    assert_true(test::contains(res[2].reason, "vo.search_area: must be larger than vo.patch_size"));
    const int best = res[0].n.loop_error_pct <= res[1].n.loop_error_pct ? 0 : 1;
    assert_int_equal(rep.best[0], best);
    assert_int_equal(rep.best_overall, best);

    char* buf = nullptr;
    size_t len = 0;
    FILE* mem = open_memstream(&buf, &len);
    print_sweep_report(rep, mem);
    std::fclose(mem);
    const std::string table(buf, len);
    std::free(buf);
    std::printf("%s", table.c_str());
    assert_int_equal(count_of(table, "<- best"), 1);
    assert_true(
        test::contains(table, "   3             52  skipped: vo.search_area: must be larger"));
    assert_true(test::contains(table, "loop error (Eq. 6.1) against the ground truth's end"));
    assert_true(test::contains(table, "3 tests x 1 datasets: 2 ran, 1 skipped, 0 failed"));

    assert_true(write_sweep_files(rep, opt.out));
    const std::vector<std::string> csv = lines_of(test::read_file(opt.out + "/sweep.csv"));
    assert_int_equal(csv.size(), 4);
    assert_string_equal(csv[0].c_str(),
                        "dataset,test,vo.patch_size,status,reason,loop_error_pct,end_gap_mm,"
                        "distance_m,gap_from,frames,frames_per_s,realtime_pct,best,best_overall");
    assert_true(test::contains(csv[1 + best], ",ok,,"));
    assert_true(test::contains(csv[1 + best], ",ground_truth,"));
    assert_true(test::contains(csv[1 + best], ",1,1"));
    assert_true(test::contains(csv[2 - best], ",0,0"));
    assert_true(test::contains(csv[3], "rec,3,52,skipped,vo.search_area: must be larger"));
    assert_true(test::contains(test::read_file(opt.out + "/sweep-error.svg"), "Loop error"));
    assert_true(test::contains(test::read_file(opt.out + "/sweep-vo.patch_size.svg"), "rec"));
    assert_true(test::contains(test::read_file(opt.out + "/trajectories/rec-1.tum"), "# t x y z"));
}

static void test_a_dataset_that_does_not_load_stops_the_sweep(void**) {
    test::TempDir dir;
    SweepOptions opt;
    opt.datasets = {dir.file("missing")};
    opt.quiet = true;
    SweepReport rep;
    assert_int_equal(run_sweep(opt, Config{}, rep), 1);
    assert_false(rep.ran);
}

static void test_sweep_usage_errors(void**) {
    test::CommandResult r = test::run_suelo("sweep x --set vo.nope=1");
    assert_int_equal(r.exit_code, 2);
    assert_true(test::contains(r.output, "'vo.nope' is not a configuration key"));
    r = test::run_suelo("sweep x -j 0");
    assert_int_equal(r.exit_code, 2);
    assert_true(test::contains(r.output, "-j '0' is not a number of processes"));
    r = test::run_suelo("sweep");
    assert_int_equal(r.exit_code, 2);
    assert_true(test::contains(r.output, "expects one or more DATASET directories"));
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_axes_parse_and_refuse_what_the_config_refuses),
        cmocka_unit_test(test_cells_cross_the_axes_first_fastest_and_keep_the_refused),
        cmocka_unit_test(test_jobs_that_fail_or_crash_are_reported),
        cmocka_unit_test(test_a_grid_too_large_is_refused_before_planning),
        cmocka_unit_test(test_jobs_die_with_a_killed_parent),
        cmocka_unit_test(test_a_sweep_of_a_recorded_circuit),
        cmocka_unit_test(test_a_dataset_that_does_not_load_stops_the_sweep),
        cmocka_unit_test(test_sweep_usage_errors),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
