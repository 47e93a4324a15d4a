// `suelo sim` as a process: SIGTERM and SIGHUP end a recording run early
// with exit 0, the metrics and the files (the recorder's writer thread used
// to start before the signals were blocked, and took the signal's default:
// death); a closed stdout under --stdout ends the output, not the run.
#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "dataset/euroc_dataset.h"
#include "tests/support/cmocka.h"
#include "tests/support/dataset.h"
#include "tests/support/util.h"

using namespace suelo;
using test::contains;

namespace {

const char* kSmallSim =
    "[camera]\nwidth = 320\nheight = 240\nfx = 210\nfy = 210\ncx = 159.5\ncy = 119.5\n"
    "[vo]\nmax_patches = 32\n[telemetry]\nudp_peer =\n[sim]\ntexture_size = 2048\n"
    "texel_mm = 0.2\nfeature_mm = 0.8\n";

// Starts `$SUELO_CMD args` (the shell execs it, so the pid is suelo's, or
// qemu's, which passes signals on) with stdout to `out_fd`, stderr to
// `err_path`; `other_fd` (the pipe's reading end) is closed in the child.
pid_t spawn_suelo(const std::string& args, int out_fd, const std::string& err_path,
                  int other_fd = -1) {
    const char* cmd = std::getenv("SUELO_CMD");
    assert_non_null(cmd);
    const std::string line = std::string("exec ") + cmd + " " + args + " 2>" + err_path;
    const pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        dup2(out_fd, 1);
        ::close(out_fd);
        if (other_fd >= 0) ::close(other_fd);
        execl("/bin/sh", "sh", "-c", line.c_str(), static_cast<char*>(nullptr));
        _exit(127);
    }
    return pid;
}

// Waits up to `seconds` for the child; its wait status, or -1 (then killed).
int wait_for(pid_t pid, double seconds) {
    int status = 0;
    for (int i = 0; i < seconds * 100; ++i) {
        if (waitpid(pid, &status, WNOHANG) == pid) return status;
        usleep(10000);
    }
    kill(pid, SIGKILL);
    waitpid(pid, &status, 0);
    return -1;
}

// Waits until `dir` holds at least `n` entries.
bool wait_for_entries(const std::string& dir, size_t n, double seconds) {
    for (int i = 0; i < seconds * 100; ++i) {
        size_t count = 0;
        if (DIR* d = opendir(dir.c_str())) {
            while (dirent* e = readdir(d))
                count += e->d_name[0] != '.';
            closedir(d);
        }
        if (count >= n) return true;
        usleep(10000);
    }
    return false;
}

// Lines that are not comments (poses, in a TUM file).
size_t count_rows(const std::string& text) {
    size_t n = 0;
    for (size_t a = 0; a < text.size();) {
        if (text[a] != '#' && text[a] != '\n') ++n;
        const size_t b = text.find('\n', a);
        if (b == std::string::npos) break;
        a = b + 1;
    }
    return n;
}

void signal_ends_a_recording_cleanly(int sig) {
    test::TempDir dir;
    dir.write("sim.conf", kSmallSim);
    const std::string rec = dir.file("rec"), out = dir.file("out.txt");
    const int out_fd = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    assert_true(out_fd >= 0);
    const pid_t pid = spawn_suelo(
        "sim --config " + dir.file("sim.conf") + " --route none --duration 600 --record " + rec +
            " --trajectory " + dir.file("est.tum") + " --truth " + dir.file("true.tum"),
        out_fd, dir.file("err.txt"));
    ::close(out_fd);
    // Running and recording: the writer thread is up and frames are on disk
    // (under qemu this takes a while).
    const bool started = wait_for_entries(rec + "/mav0/cam0/data", 20, 120);
    if (!started) kill(pid, SIGKILL);
    assert_true(started);
    assert_int_equal(kill(pid, sig), 0);
    const int status = wait_for(pid, 60);
    const std::string err = test::read_file(dir.file("err.txt"));
    const std::string summary = test::read_file(out);
    std::printf("# signal %d: status 0x%x\n%s%s", sig, status, summary.c_str(), err.c_str());
    assert_true(status != -1 && WIFEXITED(status));
    assert_int_equal(WEXITSTATUS(status), 0);
    assert_true(contains(err, "suelo sim: interrupted"));
    assert_true(contains(summary, "- interrupted"));
    assert_true(contains(summary, "loop error"));
    assert_true(contains(summary, "recorded      "));
    // The trajectories are written, and the recording replays.
    const std::string est = test::read_file(dir.file("est.tum"));
    assert_true(count_rows(est) > 10);
    assert_true(count_rows(test::read_file(dir.file("true.tum"))) > 10);
    hal::EurocDataset ds;
    std::string error;
    assert_true(hal::load_euroc(rec, ds, error));
    assert_true(ds.frames.size() > 10);
    assert_int_equal(ds.skipped_rows, 0);
}

}  // namespace

static void test_sigterm_ends_sim_record_with_metrics_and_files(void**) {
    signal_ends_a_recording_cleanly(SIGTERM);
}

static void test_sighup_ends_sim_record_with_metrics_and_files(void**) {
    signal_ends_a_recording_cleanly(SIGHUP);
}

static void test_a_closed_stdout_does_not_end_the_run(void**) {
    test::TempDir dir;
    dir.write("sim.conf", kSmallSim);
    int fds[2];
    assert_int_equal(pipe(fds), 0);
    const pid_t pid =
        spawn_suelo("sim --config " + dir.file("sim.conf") +
                        " --route none --duration 2 --stdout --trajectory " + dir.file("est.tum"),
                    fds[1], dir.file("err.txt"), fds[0]);
    ::close(fds[1]);
    // Like `| head -1`: one line, then the reader goes away.
    std::string line;
    char c;
    while (line.size() < 200 && ::read(fds[0], &c, 1) == 1 && c != '\n')
        line += c;
    ::close(fds[0]);
    const int status = wait_for(pid, 120);
    const std::string err = test::read_file(dir.file("err.txt"));
    std::printf("# first line: %s\n# status 0x%x\n%s", line.c_str(), status, err.c_str());
    assert_true(line.size() > 2 && (line[0] == 'P' || line[0] == 'S'));
    assert_true(status != -1 && WIFEXITED(status));
    assert_int_equal(WEXITSTATUS(status), 0);
    // The whole 2 s were run: a pose per frame at 90 fps, ~180.
    assert_true(count_rows(test::read_file(dir.file("est.tum"))) > 150);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sigterm_ends_sim_record_with_metrics_and_files),
        cmocka_unit_test(test_sighup_ends_sim_record_with_metrics_and_files),
        cmocka_unit_test(test_a_closed_stdout_does_not_end_the_run),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
