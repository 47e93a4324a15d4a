// make deploy (toolchain/deploy.sh) into a temporary "SD card": the tree,
// the service unit (systemd-analyze verify where available), the binary,
// the default configuration, an existing configuration kept, refusals.
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <string>

#include "tests/support/cmocka.h"
#include "tests/support/dataset.h"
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

std::string repo_root() {
    // The tests run from the repository root (make test).
    return std::string(getenv("PWD") ? getenv("PWD") : ".");
}

mode_t mode_of(const std::string& path) {
    struct stat st {};
    if (lstat(path.c_str(), &st) != 0) return 0;
    return st.st_mode;
}

}  // namespace

static void test_deploy_into_a_root_file_system(void**) {
    const char* arm = getenv("SUELO_ARM_BIN");
    const char* host = getenv("SUELO_CMD");
    assert_non_null(arm);  // set by make test (mk/build.mk), which builds it first
    assert_non_null(host);
    test::TempDir dir;
    const std::string root = dir.file("sd");
    const std::string deploy = "bash " + repo_root() + "/toolchain/deploy.sh ";
    const std::string args = " " + std::string(arm) + " '" + host + "'";

    // Not a root file system yet: refused.
    assert_int_equal(mkdir(root.c_str(), 0755), 0);
    Shell r = sh(deploy + root + args);
    assert_int_equal(r.code, 1);
    assert_true(contains(r.out, "does not look like a root file system"));
    assert_int_equal(sh(deploy + "/" + args).code, 1);
    assert_int_equal(sh(deploy + root + "/nope" + args).code, 1);

    mkdir((root + "/etc").c_str(), 0755);
    mkdir((root + "/usr").c_str(), 0755);
    r = sh(deploy + root + args);
    std::printf("# %s", r.out.c_str());
    assert_int_equal(r.code, 0);
    // The tree.
    assert_int_equal(mode_of(root + "/usr/local/bin/suelo") & 0777, 0755);
    assert_int_equal(mode_of(root + "/etc/suelo/suelo.conf") & 0777, 0644);
    assert_true(S_ISREG(mode_of(root + "/etc/systemd/system/suelo.service")));
    const std::string wants = root + "/etc/systemd/system/multi-user.target.wants/suelo.service";
    assert_true(S_ISLNK(mode_of(wants)));
    char target[256] = {};
    assert_true(readlink(wants.c_str(), target, sizeof target - 1) > 0);
    assert_string_equal(target, "../suelo.service");
    assert_true(S_ISREG(mode_of(root + "/usr/lib/sysusers.d/suelo.conf")));
    assert_true(S_ISREG(mode_of(root + "/etc/udev/rules.d/60-suelo.rules")));
    // The binary: the robot's, byte for byte, static ARM.
    assert_true(test::read_file(root + "/usr/local/bin/suelo") == test::read_file(arm));
    r = sh("file -b " + root + "/usr/local/bin/suelo");
    assert_true(contains(r.out, "ELF 32-bit"));
    assert_true(contains(r.out, "ARM"));
    assert_true(contains(r.out, "statically linked"));
    // The unit: runs as its own user with the device groups, restarts, and
    // stops the motors whatever ended it.
    const std::string unit = test::read_file(root + "/etc/systemd/system/suelo.service");
    for (const char* line :
         {"User=suelo\n", "SupplementaryGroups=video i2c gpio dialout\n",
          "ExecStart=/usr/local/bin/suelo run --config /etc/suelo/suelo.conf\n",
          "ExecStopPost=/usr/local/bin/suelo motors-off --config /etc/suelo/suelo.conf\n",
          "Restart=on-failure\n", "AmbientCapabilities=CAP_SYS_NICE CAP_IPC_LOCK\n",
          "WantedBy=multi-user.target\n"})
        assert_true(contains(unit, line));
    const std::string users = test::read_file(root + "/usr/lib/sysusers.d/suelo.conf");
    assert_true(contains(users, "u suelo "));
    assert_true(contains(users, "m suelo i2c"));
    if (sh("command -v systemd-analyze").code == 0) {
        // verify checks the binaries exist: point them into the SD card.
        std::string local = unit;
        for (size_t at; (at = local.find("/usr/local/bin/suelo")) != std::string::npos;)
            local.replace(at, 20, "@BIN@");
        for (size_t at; (at = local.find("@BIN@")) != std::string::npos;)
            local.replace(at, 5, root + "/usr/local/bin/suelo");
        test::write_file(dir.file("suelo.service"), local);
        r = sh("systemd-analyze verify " + dir.file("suelo.service"));
        std::printf("# systemd-analyze verify: exit %d %s\n", r.code, r.out.c_str());
        assert_int_equal(r.code, 0);
    } else {
        std::printf("# systemd-analyze not installed: unit not verified\n");
    }
    // The configuration is the default one and loads.
    r = sh(std::string(host) + " config --config " + root + "/etc/suelo/suelo.conf");
    assert_int_equal(r.code, 0);
    // Deploying again keeps the user's configuration.
    test::write_file(root + "/etc/suelo/suelo.conf", "[camera]\ndevice = /dev/video2\n");
    r = sh(deploy + root + args);
    assert_int_equal(r.code, 0);
    assert_true(contains(r.out, "kept"));
    assert_true(contains(test::read_file(root + "/etc/suelo/suelo.conf"), "/dev/video2"));
    assert_true(contains(test::read_file(root + "/etc/suelo/suelo.conf.dist"), "[camera]"));
    // Not the robot's binary: refused.
    test::write_file(dir.file("fake-bin"), "#!/bin/sh\n");
    r = sh(deploy + root + " " + dir.file("fake-bin") + " '" + host + "'");
    assert_int_equal(r.code, 1);
    assert_true(contains(r.out, "is not the robot's static ARM binary"));
}

// The binary deployed is the robot's (app/main.cpp): none of the
// simulator's, the sweep's, the mosaic's or the aligner benchmark's code is
// linked in, and their commands are refused by name, pointing to the
// laptop's build, which has them.
static void test_the_robot_binary_has_the_robots_commands_alone(void**) {
    const char* arm = getenv("SUELO_ARM_BIN");
    const char* host = getenv("SUELO_CMD");
    assert_non_null(arm);
    assert_non_null(host);
    Shell r = sh(std::string("arm-linux-gnueabihf-nm -C ") + arm + " | grep -c ' suelo::'");
    assert_int_equal(r.code, 0);
    assert_true(std::atoi(r.out.c_str()) > 1000);  // symbols there to look at
    r = sh(std::string("arm-linux-gnueabihf-nm -C ") + arm +
           " | grep -E ' "
           "suelo::(sim::|mosaic::|run_sim\\(|run_sweep\\(|run_mosaic\\(|run_optimizers\\(|"
           "run_error_surface\\()' | head -3");
    std::printf("# laptop symbols in the robot's binary: '%s'\n", r.out.c_str());
    assert_string_equal(r.out.c_str(), "");
    r = sh(std::string("arm-linux-gnueabihf-nm -C ") + arm + " | grep -c ' suelo::run_robot('");
    assert_string_equal(r.out.c_str(), "1\n");
    const std::string qemu = std::string("qemu-arm-static -L / ") + arm;
    for (const char* name : {"sim", "sweep", "mosaic", "error-surface", "optimizers", "station"}) {
        r = sh(qemu + " " + name + " --help");
        assert_int_equal(r.code, 2);
        assert_true(contains(r.out, std::string("suelo ") + name +
                                        ": a laptop command, not in this build (the robot's"));
#ifndef SUELO_HAVE_STATION
        if (std::string(name) == "station") continue;  // the ARM tests' laptop build has none
#endif
        assert_int_equal(sh(std::string(host) + " " + name + " --help").code, 0);
    }
    r = sh(qemu + " --version");
    assert_true(contains(r.out, "(armhf build, the robot's commands)"));
    assert_int_equal(sh(qemu + " run --help").code, 0);
    assert_int_equal(sh(qemu + " replay --help").code, 0);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_deploy_into_a_root_file_system),
        cmocka_unit_test(test_the_robot_binary_has_the_robots_commands_alone),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
