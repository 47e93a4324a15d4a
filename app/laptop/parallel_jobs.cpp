#include "app/laptop/parallel_jobs.h"

#include <poll.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <vector>

namespace suelo {
namespace {

struct Child {
    pid_t pid;
    int fd;  // the read end of its result pipe
    size_t k;
    std::string bytes;
};

void write_all(int fd, const std::string& bytes) {
    size_t done = 0;
    while (done < bytes.size()) {
        const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) return;  // the parent reads to the end; nothing else to do
        done += static_cast<size_t>(n);
    }
}

// In the child: the job, its result on the pipe, and out.
[[noreturn]] void child_main(size_t k, int fd,
                             const std::function<bool(size_t, std::string&)>& job) {
    std::string result;
    const bool ok = job(k, result);
    if (ok) write_all(fd, result);
    ::close(fd);
    std::fflush(stdout);
    std::fflush(stderr);
    ::_exit(ok ? 0 : 1);
}

// 0 with the child added to `running`, or a negative errno (reported).
int start(size_t k, const std::function<bool(size_t, std::string&)>& job,
          std::vector<Child>& running) {
    int p[2];
    if (::pipe(p) != 0) {
        const int e = errno;
        std::fprintf(stderr, "suelo: cannot make a pipe for job %zu: %s\n", k, std::strerror(e));
        return -e;
    }
    std::fflush(stdout);  // or the child would print what the parent had buffered
    std::fflush(stderr);
    const pid_t parent = ::getpid();
    const pid_t pid = ::fork();
    if (pid < 0) {
        const int e = errno;
        std::fprintf(stderr, "suelo: cannot start job %zu: %s\n", k, std::strerror(e));
        ::close(p[0]);
        ::close(p[1]);
        return -e;
    }
    if (pid == 0) {
        // A job never outlives its parent, however the parent ends (SIGKILL
        // included); a parent already gone before this line: end now.
        ::prctl(PR_SET_PDEATHSIG, SIGKILL);
        if (::getppid() != parent) ::_exit(1);
        ::close(p[0]);
        child_main(k, p[1], job);
    }
    ::close(p[1]);
    running.push_back(Child{pid, p[0], k, {}});
    return 0;
}

JobOutcome outcome_of(int status, std::string bytes) {
    JobOutcome o;
    char why[64] = "";
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
        o.ok = true;
        o.result = std::move(bytes);
        return o;
    }
    if (WIFSIGNALED(status))
        std::snprintf(why, sizeof why, "killed by signal %d (%s)", WTERMSIG(status),
                      strsignal(WTERMSIG(status)));
    else
        std::snprintf(why, sizeof why, "exit status %d", WEXITSTATUS(status));
    o.why = why;
    return o;
}

// Reads what the children have written; each whose pipe has closed (it
// exited) is reaped and reported. False on a poll error (reported).
bool collect(std::vector<Child>& running,
             const std::function<void(size_t, const JobOutcome&)>& done) {
    std::vector<pollfd> fds;
    for (const Child& c : running)
        fds.push_back(pollfd{c.fd, POLLIN, 0});
    if (::poll(fds.data(), fds.size(), -1) < 0) {
        if (errno == EINTR) return true;
        std::fprintf(stderr, "suelo: poll: %s\n", std::strerror(errno));
        return false;
    }
    for (size_t i = fds.size(); i-- > 0;) {
        if (!fds[i].revents) continue;
        Child& c = running[i];
        char buf[4096];
        const ssize_t n = ::read(c.fd, buf, sizeof buf);
        if (n > 0) c.bytes.append(buf, static_cast<size_t>(n));
        if (n > 0 || (n < 0 && errno == EINTR)) continue;
        ::close(c.fd);
        int status = 0;
        while (::waitpid(c.pid, &status, 0) < 0 && errno == EINTR) {
        }
        const size_t k = c.k;
        const JobOutcome o = outcome_of(status, std::move(c.bytes));
        running.erase(running.begin() + static_cast<std::ptrdiff_t>(i));
        done(k, o);
    }
    return true;
}

}  // namespace

int run_parallel_jobs(size_t count, int jobs,
                      const std::function<bool(size_t k, std::string& result)>& job,
                      const std::function<void(size_t k, const JobOutcome& outcome)>& done) {
    std::vector<Child> running;
    int error = 0;
    size_t next = 0;
    for (;;) {
        while (error == 0 && next < count && running.size() < static_cast<size_t>(jobs))
            error = start(next++, job, running);
        if (running.empty()) break;
        if (!collect(running, done)) {
            for (const Child& c : running) {  // not left running, nor as zombies
                ::kill(c.pid, SIGKILL);
                ::waitpid(c.pid, nullptr, 0);
            }
            return -EIO;
        }
    }
    return error;
}

}  // namespace suelo
