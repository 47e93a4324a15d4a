// Independent jobs in child processes, up to N at once (`suelo sweep -j N`).
// Each child is a fork of this process (no exec): it runs its job, sends
// the job's result bytes back on a pipe and exits. A job that crashes or
// exits without a result takes only its own process down and is reported
// with the reason; the others carry on.
#pragma once

#include <cstddef>
#include <functional>
#include <string>

namespace suelo {

struct JobOutcome {
    bool ok = false;
    std::string result;  // the bytes the job returned (ok)
    std::string why;     // what went wrong (not ok): "exit status 1", "killed by signal 11"
};

// Runs job(k) for k in 0..count-1, at most `jobs` at a time. job() runs in
// the child and returns false for a failure (its exit status is then 1),
// else true with `result` set. done(k, outcome) runs in the parent as each
// one ends, in the order they end. Returns 0, or a negative errno when no
// process or pipe could be made (reported on stderr).
int run_parallel_jobs(size_t count, int jobs,
                      const std::function<bool(size_t k, std::string& result)>& job,
                      const std::function<void(size_t k, const JobOutcome& outcome)>& done);

}  // namespace suelo
