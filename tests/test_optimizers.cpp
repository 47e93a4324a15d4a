// suelo optimizers on a dataset the test writes (frames rendered from the
// simulator's procedural floor along a known drive): the table's values,
// the charts, determinism for a seed and bad input; and error-surface's
// aligner paths on the same floor.
#include <sys/stat.h>

#include <cstdio>
#include <cstring>
#include <sstream>
#include <string>

#include "tests/support/cmocka.h"
#include "tests/support/dataset.h"
#include "tests/support/util.h"

using namespace suelo;
using test::contains;

namespace {

// One table row: the success percentages at the eight offsets.
struct TableRow {
    double success[8] = {};
    double median = 0, bright = 0;
};

bool find_row(const std::string& out, const char* method, const char* cost, TableRow& row) {
    std::istringstream lines(out);
    std::string line;
    while (std::getline(lines, line)) {
        char m[40], c[20];
        double conv, iter, evals, us, p90;
        TableRow r;
        if (std::sscanf(line.c_str(),
                        "%39s %19s %lf %lf %lf %lf %lf %lf %lf %lf %lf %lf %lf %lf %lf %lf %lf", m,
                        c, &r.success[0], &r.success[1], &r.success[2], &r.success[3],
                        &r.success[4], &r.success[5], &r.success[6], &r.success[7], &r.median, &p90,
                        &conv, &iter, &evals, &us, &r.bright) == 17 &&
            std::strcmp(m, method) == 0 && std::strcmp(c, cost) == 0) {
            row = r;
            return true;
        }
    }
    return false;
}

}  // namespace

static void test_optimizers_tool(void**) {
    test::TempDir dir;
    test::DriveSpec d;
    d.duration_s = 0.5;
    test::write_dataset(dir.path(), d);
    const std::string cmd =
        "optimizers " + dir.path() + " --frames 3 --patches 4 --seed 5 --out " + dir.path();
    auto r = test::run_suelo(cmd);
    std::printf("%s", r.output.c_str());
    assert_int_equal(r.exit_code, 0);
    assert_true(contains(r.output, "suelo optimizers: frame 3/3"));  // progress
    assert_true(contains(r.output, "summary       12 patches from 3 frames"));
    TableRow def, ex, ic, ssd;
    assert_true(find_row(r.output, "default", "zero-mean", def));
    assert_true(find_row(r.output, "exhaustive", "zero-mean", ex));
    assert_true(find_row(r.output, "inverse-compositional", "zero-mean", ic));
    assert_true(find_row(r.output, "exhaustive", "ssd", ssd));
    for (int i = 0; i < 4; ++i) {  // offsets 0..3 px
        assert_true(def.success[i] > 90);
        assert_true(ex.success[i] > 90);
    }
    assert_true(ex.success[7] > 90);  // it searches +/-16 px
    assert_true(ic.success[0] > 90 && ic.success[1] > 90);
    assert_true(ic.success[7] < 50);  // 15 px is far outside its basin
    assert_true(def.median < 0.1 && ex.median < 0.2);
    assert_true(ex.bright > 90);  // the zero-mean cost ignores the +25 grey step
    const std::string svg = test::read_file(dir.file("optimizers-success.svg"));
    assert_true(contains(svg, "<svg") && contains(svg, "levenberg-marquardt (ssd)"));
    assert_true(contains(test::read_file(dir.file("optimizers-error-time.svg")), "<circle"));
    // The same seed, the same table (times aside).
    auto again = test::run_suelo(cmd);
    TableRow pso1, pso2;
    assert_true(find_row(r.output, "pso", "zero-mean", pso1));
    assert_true(find_row(again.output, "pso", "zero-mean", pso2));
    assert_memory_equal(pso1.success, pso2.success, sizeof pso1.success);
    assert_true(pso1.median == pso2.median);
}

static void test_optimizers_bad_input(void**) {
    test::TempDir dir;
    auto r = test::run_suelo("optimizers " + dir.file("missing"));
    assert_int_equal(r.exit_code, 1);
    assert_true(contains(r.output, "cannot open"));
    r = test::run_suelo("optimizers " + dir.path() + " --frames 0");
    assert_int_equal(r.exit_code, 2);
    assert_true(contains(r.output, "--frames '0' is not a number from 1"));
    r = test::run_suelo("optimizers " + dir.path() + " --patches 200");
    assert_int_equal(r.exit_code, 2);
    r = test::run_suelo("optimizers " + dir.path() + " --seed x");
    assert_int_equal(r.exit_code, 2);
    r = test::run_suelo("optimizers");
    assert_int_equal(r.exit_code, 2);
    test::DriveSpec d;
    d.duration_s = 0.4;
    test::write_dataset(dir.path(), d);
    r = test::run_suelo("optimizers " + dir.path() + " --out /nonexistent-dir");
    assert_int_equal(r.exit_code, 1);
    assert_true(contains(r.output, "its directory /nonexistent-dir: No such file or directory"));
    // A FIFO where a chart goes: refused before the alignments, not after.
    const std::string od = dir.file("od");
    assert_int_equal(mkdir(od.c_str(), 0755), 0);
    assert_int_equal(mkfifo((od + "/optimizers-success.svg").c_str(), 0600), 0);
    r = test::run_suelo("optimizers " + dir.path() + " --out " + od);
    assert_int_equal(r.exit_code, 1);
    assert_true(contains(r.output, "optimizers-success.svg: cannot write: a FIFO"));
}

static void test_error_surface_paths(void**) {
    test::TempDir dir;
    test::DriveSpec d;
    d.duration_s = 0.5;
    test::write_dataset(dir.path(), d);
    auto r = test::run_suelo("error-surface " + dir.path() + " --frame 35 --paths --out " +
                             dir.file("s.svg"));
    assert_int_equal(r.exit_code, 0);
    for (const char* m : {"default", "exhaustive", "gradient", "gauss-newton",
                          "inverse-compositional", "levenberg-marquardt", "pso"})
        assert_true(contains(r.output, std::string("path          ") + m));
    assert_true(contains(r.output, "inverse-compositional  converged"));
    const std::string svg = test::read_file(dir.file("s.svg"));
    assert_true(contains(svg, ">levenberg-marquardt</text>"));  // the legend
    // Without --paths, no paths.
    r = test::run_suelo("error-surface " + dir.path() + " --frame 35 --out " + dir.file("n.svg"));
    assert_false(contains(r.output, "path   "));
    assert_false(contains(test::read_file(dir.file("n.svg")), ">pso</text>"));
}

// Issue 24 item 7: a --patch outside the image was scored (read) before the
// bounds check (a segfault), and --frame 99999999999 was cut to 1215752191.
static void test_error_surface_bounds_before_reading(void**) {
    test::TempDir dir;
    test::DriveSpec d;
    d.duration_s = 0.4;
    test::write_dataset(dir.path(), d);
    const std::string es = "error-surface " + dir.path() + " --out " + dir.file("s.svg");
    for (const char* patch : {"-99999,-99999", "100,2000", "2147483647,2147483647"}) {
        const auto r = test::run_suelo(es + " --frame 5 --patch " + patch);
        if (r.exit_code != 1) std::printf("%s", r.output.c_str());
        assert_int_equal(r.exit_code, 1);
        assert_true(contains(r.output, "px search must lie inside the"));
    }
    auto r = test::run_suelo(es + " --frame 99999999999");
    assert_int_equal(r.exit_code, 2);
    assert_true(contains(r.output, "--frame '99999999999' is not a frame number"));
    assert_false(contains(r.output, "1215752191"));
    r = test::run_suelo(es + " --frame 5 --patch 99999999999,5");
    assert_int_equal(r.exit_code, 2);
    assert_true(contains(r.output, "--patch '99999999999,5' is not X,Y"));
    r = test::run_suelo("optimizers " + dir.path() + " --frames 1000000");
    assert_int_equal(r.exit_code, 2);
    assert_true(contains(r.output, "is not a number from 1 to 100000"));
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_optimizers_tool),
        cmocka_unit_test(test_optimizers_bad_input),
        cmocka_unit_test(test_error_surface_paths),
        cmocka_unit_test(test_error_surface_bounds_before_reading),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
