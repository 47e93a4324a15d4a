// toolchain/check_layers.sh (make check-layers) on scratch trees: an upward
// include caught whether written "..." or <...>, system headers left alone,
// and the layer table it gives the build (--make: one library per layer,
// linked in this order) keeping the simulator and the mosaic out of the
// robot's commands.
#include <cstdio>
#include <cstdlib>
#include <string>

#include "tests/support/cmocka.h"
#include "tests/support/util.h"

using namespace suelo;
using test::contains;

namespace {

struct Shell {
    int code;
    std::string out;
};

Shell sh(const std::string& cmd) {
    Shell r{0, ""};
    FILE* p = popen((cmd + " 2>&1").c_str(), "r");
    assert_non_null(p);
    char buf[4096];
    size_t n;
    while ((n = fread(buf, 1, sizeof buf, p)) > 0)
        r.out.append(buf, n);
    const int st = pclose(p);
    r.code = WIFEXITED(st) ? WEXITSTATUS(st) : 128;
    return r;
}

// The script, run from the repository root (make test runs the tests there).
std::string check_layers() {
    return "bash " + std::string(getenv("PWD") ? getenv("PWD") : ".") +
           "/toolchain/check_layers.sh ";
}

// A tree with base/ and vo/, vo/track.cpp including `includes`.
void make_tree(const test::TempDir& dir, const std::string& includes) {
    assert_int_equal(sh("mkdir -p " + dir.file("base") + " " + dir.file("vo")).code, 0);
    dir.write("base/ring.h", "#pragma once\n");
    dir.write("vo/track.h", "#pragma once\n#include \"base/ring.h\"\n");
    dir.write("vo/track.cpp", "#include \"vo/track.h\"\n" + includes + "int f() { return 1; }\n");
}

}  // namespace

static void test_includes_down_and_system_headers_pass(void**) {
    test::TempDir dir;
    make_tree(dir,
              "#include <base/ring.h>\n#include <vector>\n#include <Eigen/Dense>\n"
              "#include <linux/videodev2.h>\n#include <sys/stat.h>\n#include <map>\n");
    const Shell r = sh(check_layers() + dir.path());
    std::printf("# %s", r.out.c_str());
    assert_int_equal(r.code, 0);
    assert_true(contains(r.out, "check-layers: 3 files, every include points down"));
}

static void test_an_upward_angle_include_is_caught(void**) {
    test::TempDir dir;
    make_tree(dir, "#include <vector>\n#  include <firmware/robot/robot.h>\n");
    const Shell r = sh(check_layers() + dir.path());
    std::printf("# %s", r.out.c_str());
    assert_int_equal(r.code, 1);
    assert_true(contains(r.out,
                         "vo/track.cpp:3: vo/ may not include <firmware/robot/robot.h> "
                         "(firmware/robot/)"));
}

static void test_an_upward_quoted_include_is_caught(void**) {
    test::TempDir dir;
    make_tree(dir, "#include \"map/floor_map.h\"\n");
    const Shell r = sh(check_layers() + dir.path());
    assert_int_equal(r.code, 1);
    assert_true(contains(r.out, "vo/track.cpp:2: vo/ may not include \"map/floor_map.h\" (map/)"));
}

// What mk/build.mk links: each layer's library before those it may use.
static void test_the_link_table(void**) {
    const Shell r = sh(check_layers() + "--make");
    assert_int_equal(r.code, 0);
    assert_true(contains(r.out, "\nLAYER_USES_map := vo base \n"));
    assert_true(contains(r.out, "\nLAYER_USES_drivers := hal base \n"));
    // The robot's commands (app/) reach neither the simulator, the mosaic
    // nor the station; the laptop's (app/laptop/) all three.
    const size_t app = r.out.find("\nLAYER_USES_app := ");
    assert_true(app != std::string::npos);
    const std::string robot = r.out.substr(app, r.out.find('\n', app + 1) - app);
    assert_true(contains(robot, " firmware/robot "));
    assert_false(contains(robot, "hal/sim"));
    assert_false(contains(robot, "mosaic"));
    assert_false(contains(robot, "station"));
    assert_true(contains(r.out, "\nLAYER_USES_app/laptop := app station "));
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_includes_down_and_system_headers_pass),
        cmocka_unit_test(test_an_upward_angle_include_is_caught),
        cmocka_unit_test(test_an_upward_quoted_include_is_caught),
        cmocka_unit_test(test_the_link_table),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
