// The two rules of files (base/input_file.h, base/durable_file.h): what is
// read from outside is a regular file within its bounds, refused with the
// file and the reason otherwise, never waited on; what is written replaces
// only a regular file, through a new temporary, and a failed write leaves
// the old file whole.
#include <dirent.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <string>

#include "base/durable_file.h"
#include "base/input_file.h"
#include "tests/support/cmocka.h"
#include "tests/support/dataset.h"
#include "tests/support/util.h"

using namespace suelo;
using test::contains;

namespace {

// Opens `path` as `kind` and reads it whole; the refusal's text, or "".
std::string refusal_of(const std::string& path, InputKind kind) {
    InputFile f;
    std::string all;
    if (f.open(path, kind) && f.read_all(all)) return "";
    return f.error();
}

}  // namespace

std::string base_name(const std::string& p) {
    return p.substr(p.find_last_of('/') + 1);
}

static void test_input_regular_file_reads_lines_as_getline(void**) {
    test::TempDir dir;
    dir.write("a.csv", "1,2\r\n\n3,4\nlast");
    InputFile f;
    assert_true(f.open(dir.file("a.csv"), InputKind::kIndexCsv));
    std::string line;
    assert_true(f.next_line(line));
    assert_string_equal(line.c_str(), "1,2\r");
    assert_true(f.next_line(line));
    assert_string_equal(line.c_str(), "");
    assert_true(f.next_line(line));
    assert_string_equal(line.c_str(), "3,4");
    assert_true(f.next_line(line));
    assert_string_equal(line.c_str(), "last");
    assert_false(f.next_line(line));
    assert_true(f.error().empty());
    assert_int_equal(f.line_number(), 4);
    std::string all, error;
    assert_true(read_input_file(dir.file("a.csv"), InputKind::kConfig, all, error));
    assert_string_equal(all.c_str(), "1,2\r\n\n3,4\nlast");
}

static void test_input_refuses_what_is_not_a_regular_file(void**) {
    test::TempDir dir;
    const std::string fifo = dir.file("fifo");
    assert_int_equal(mkfifo(fifo.c_str(), 0600), 0);
    alarm(10);  // opening a FIFO for reading without O_NONBLOCK waits for ever
    std::string why = refusal_of(fifo, InputKind::kIndexCsv);
    alarm(0);
    assert_true(contains(why, fifo + ": not a regular file (a FIFO)"));
    why = refusal_of(dir.path(), InputKind::kCameraYaml);
    assert_true(contains(why, dir.path() + ": not a regular file (a directory)"));
    why = refusal_of("/dev/null", InputKind::kConfig);
    assert_true(contains(why, "/dev/null: not a regular file (a character device)"));
    const std::string zero = dir.file("imu.csv");
    assert_int_equal(symlink("/dev/zero", zero.c_str()), 0);
    why = refusal_of(zero, InputKind::kImuCsv);
    assert_true(contains(why, zero + ": not a regular file (a character device)"));
    InputFile missing;
    assert_false(missing.open(dir.file("none"), InputKind::kRoute));
    assert_true(missing.missing());
    assert_true(contains(missing.error(), "none: cannot open: No such file or directory"));
}

static void test_input_refuses_a_file_over_its_size_before_reading(void**) {
    test::TempDir dir;
    const std::string big = dir.file("sensor.yaml");
    const int fd = ::open(big.c_str(), O_WRONLY | O_CREAT, 0600);
    assert_true(fd >= 0);
    // Sparse: 20 GB that take no disk, refused from fstat alone.
    assert_int_equal(ftruncate(fd, off_t{20} * 1000 * 1000 * 1000), 0);
    ::close(fd);
    const std::string why = refusal_of(big, InputKind::kImuCsv);
    assert_true(contains(why, big + ": too large for an IMU file (20000000000 bytes, the limit " +
                                  std::to_string(4 * kGiB) + ")"));
    dir.write("small.yaml", std::string(70 * 1024, '#'));
    assert_true(contains(refusal_of(dir.file("small.yaml"), InputKind::kCameraYaml),
                         "too large for a camera file (71680 bytes, the limit 65536)"));
    // A caller's tighter bound (a map of map.max_keyframes).
    InputFile f;
    dir.write("map", std::string(100, 'x'));
    assert_false(f.open(dir.file("map"), InputKind::kFloorMap, 99));
    assert_int_equal(static_cast<int>(f.refusal()),
                     static_cast<int>(InputFile::Refusal::kTooLarge));
}

static void test_input_refuses_a_line_over_its_bound(void**) {
    test::TempDir dir;
    const size_t limit = input_limits(InputKind::kIndexCsv).max_line;
    dir.write("ok.csv", "1,a\n" + std::string(limit, 'x') + "\n2,b\n");
    assert_string_equal(refusal_of(dir.file("ok.csv"), InputKind::kIndexCsv).c_str(), "");
    dir.write("long.csv", "1,a\n2,b\n" + std::string(limit + 1, 'x'));
    InputFile f;
    assert_true(f.open(dir.file("long.csv"), InputKind::kIndexCsv));
    std::string line;
    assert_true(f.next_line(line));
    assert_true(f.next_line(line));
    assert_false(f.next_line(line));
    assert_true(contains(f.error(),
                         "long.csv:3: a line over 4096 bytes (the limit for an index "
                         "file)"));
    assert_int_equal(static_cast<int>(f.refusal()),
                     static_cast<int>(InputFile::Refusal::kLineTooLong));
}

static void test_output_path_absent_or_regular_else_refused(void**) {
    test::TempDir dir;
    std::string error;
    assert_true(check_output_path(dir.file("new.tum"), error));
    dir.write("old.tum", "x");
    assert_true(check_output_path(dir.file("old.tum"), error));
    assert_false(check_output_path(dir.path(), error));
    assert_true(contains(error, dir.path() + ": cannot write: a directory, not a regular file"));
    const std::string fifo = dir.file("fifo");
    assert_int_equal(mkfifo(fifo.c_str(), 0600), 0);
    assert_false(check_output_path(fifo, error));
    assert_true(contains(error, fifo + ": cannot write: a FIFO, not a regular file"));
    assert_false(check_output_path("/dev/null", error));
    assert_true(contains(error, "/dev/null: cannot write: a character device, not a regular file"));
    assert_false(check_output_path(dir.file("no/such/dir.png"), error));
    assert_true(contains(error, "no/such/dir.png: cannot write: its directory"));
    assert_false(check_output_path("", error));
    // Writing refuses what checking refuses: the FIFO stays a FIFO.
    assert_false(write_file_durably(fifo, "abc", 3, error));
    struct stat st {};
    assert_int_equal(lstat(fifo.c_str(), &st), 0);
    assert_true(S_ISFIFO(st.st_mode));
}

// A directory nothing can be made in is refused before the work, though
// access(2) lets root pass (/proc); two spellings of one file are one
// output (./o.tum and o.tum: --plot ./o.tum wrote the SVG over the
// trajectory).
static void test_output_checks_by_making_and_by_resolving(void**) {
    std::string error;
    assert_false(check_output_path("/proc/suelo-probe.map", error));
    assert_true(test::contains(error, "/proc/suelo-probe.map: cannot write in /proc"));
    const test::TempDir dir;
    assert_true(check_output_path(dir.file("o.tum"), error));
    DIR* d = opendir(dir.path().c_str());
    int entries = 0;
    while (const dirent* e = readdir(d))
        entries += e->d_name[0] != '.' || std::strncmp(e->d_name, ".suelo", 6) == 0;
    closedir(d);
    assert_int_equal(entries, 0);  // the probe left nothing behind
    assert_true(same_output(dir.file("o.tum"), dir.path() + "/./o.tum"));
    assert_true(
        same_output(dir.file("o.tum"), dir.path() + "/../" + base_name(dir.path()) + "/o.tum"));
    assert_false(same_output(dir.file("o.tum"), dir.file("p.tum")));
}

static void test_durable_write_replaces_only_when_committed(void**) {
    test::TempDir dir;
    const std::string path = dir.file("map");
    dir.write("map", "old");
    std::string error;
    {
        DurableFile f;
        assert_true(f.open(path, error));
        std::fputs("half of the new", f.stream());
        std::fflush(f.stream());
        assert_true(test::read_file(path) == "old");  // written beside, not over
        assert_true(contains(f.temporary(), path + ".tmp-"));
    }  // abandoned: an error path
    assert_true(test::read_file(path) == "old");
    assert_int_equal(system(("test $(ls " + dir.path() + " | wc -l) = 1").c_str()), 0);
    assert_true(write_file_durably(path, "new", 3, error));
    assert_true(test::read_file(path) == "new");
}

static void test_durable_write_never_follows_a_symlink_and_keeps_the_target_on_failure(void**) {
    test::TempDir dir;
    const std::string path = dir.file("out.svg");
    dir.write("out.svg", "old");
    dir.write("victim", "keep me");
    // A symlink planted at every name the temporary could take next.
    DurableFile probe;
    std::string error;
    assert_true(probe.open(path, error));
    const std::string used = probe.temporary();
    probe.abandon();
    const std::string prefix = used.substr(0, used.rfind('-') + 1);
    const unsigned next = static_cast<unsigned>(std::stoul(used.substr(used.rfind('-') + 1))) + 1;
    for (unsigned i = next; i < next + 3; ++i)
        assert_int_equal(symlink(dir.file("victim").c_str(), (prefix + std::to_string(i)).c_str()),
                         0);
    assert_true(write_file_durably(path, "new", 3, error));
    assert_true(test::read_file(dir.file("victim")) == "keep me");
    assert_true(test::read_file(path) == "new");
    // A write that fails (a full disk: /dev/full would say ENOSPC; here the
    // stream's error flag) leaves the target whole.
    DurableFile f;
    assert_true(f.open(path, error));
    std::fputs("partial", f.stream());
    ::close(fileno(f.stream()));  // every later write and the flush fail
    assert_false(f.commit(error));
    assert_true(contains(error, path + ": write failed"));
    assert_true(test::read_file(path) == "new");
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_input_regular_file_reads_lines_as_getline),
        cmocka_unit_test(test_input_refuses_what_is_not_a_regular_file),
        cmocka_unit_test(test_input_refuses_a_file_over_its_size_before_reading),
        cmocka_unit_test(test_input_refuses_a_line_over_its_bound),
        cmocka_unit_test(test_output_path_absent_or_regular_else_refused),
        cmocka_unit_test(test_output_checks_by_making_and_by_resolving),
        cmocka_unit_test(test_durable_write_replaces_only_when_committed),
        cmocka_unit_test(
            test_durable_write_never_follows_a_symlink_and_keeps_the_target_on_failure),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
