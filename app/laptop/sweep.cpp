#include "app/laptop/sweep.h"

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>

#include "app/laptop/parallel_jobs.h"
#include "app/laptop/sweep_report.h"
#include "app/replay_runner.h"
#include "dataset/euroc_dataset.h"
#include "hal/linux/clock_linux.h"

namespace suelo {
namespace {

// The datasets' directory names, made unique ("floor", "floor-2").
std::vector<std::string> dataset_labels(const std::vector<std::string>& paths) {
    std::vector<std::string> labels;
    for (const std::string& p : paths) {
        std::string name = p;
        while (name.size() > 1 && name.back() == '/')
            name.pop_back();
        name = name.substr(name.find_last_of('/') + 1);  // npos + 1: all of it
        std::string label = name;
        for (int n = 2; std::find(labels.begin(), labels.end(), label) != labels.end(); ++n)
            label = name + "-" + std::to_string(n);
        labels.push_back(label);
    }
    return labels;
}

// Every dataset loads (its index files), or none is replayed: a mistyped
// path is one error, not one failure per cell. Their bad rows are listed
// here, once, not by every replay.
bool datasets_load(const std::vector<std::string>& paths) {
    for (const std::string& p : paths) {
        hal::EurocDataset ds;
        std::string error;
        if (!hal::load_euroc(p, ds, error)) {
            std::fprintf(stderr, "suelo sweep: %s\n", error.c_str());
            return false;
        }
        for (size_t i = 0; i < ds.problems.size() && i < 20; ++i)
            std::fprintf(stderr, "suelo sweep: %s\n", ds.problems[i].c_str());
        if (ds.problems.size() > 20)
            std::fprintf(stderr, "suelo sweep: %s: ... and %zu more problems\n", p.c_str(),
                         ds.problems.size() - 20);
    }
    return true;
}

bool make_dir(const std::string& dir) {
    if (::mkdir(dir.c_str(), 0755) == 0 || errno == EEXIST) return true;
    std::fprintf(stderr, "suelo sweep: %s: cannot create: %s\n", dir.c_str(), std::strerror(errno));
    return false;
}

std::string config_text(const Config& cfg) {
    char* buf = nullptr;
    size_t len = 0;
    FILE* f = open_memstream(&buf, &len);
    print_config(cfg, f);
    std::fclose(f);
    std::string text(buf, len);
    std::free(buf);
    return text;
}

// The cell whose configuration is the base one, -1 when none is.
int find_base_cell(const std::vector<SweepCell>& cells, const Config& base) {
    const std::string want = config_text(base);
    for (size_t k = 0; k < cells.size(); ++k)
        if (cells[k].skipped.empty() && config_text(cells[k].cfg) == want)
            return static_cast<int>(k);
    return -1;
}

// One replay of one cell on one dataset (in a child process).
bool replay_cell(const SweepOptions& opt, const SweepReport& rep, size_t d, size_t k,
                 std::string& result) {
    ReplayOptions ro;
    ro.dataset = opt.datasets[d];
    ro.trajectory = opt.out.empty() ? ""  // none kept: the replay discards it
                                    : opt.out + "/trajectories/" + rep.datasets[d] + "-" +
                                          std::to_string(k + 1) + ".tum";
    ro.quiet = true;
    ro.list_problems = false;  // datasets_load() listed them
    ReplaySummary s;
    if (run_replay(ro, rep.cells[k].cfg, s) != 0) return false;
    CellNumbers n;
    n.loop_error_pct = s.loop_error_pct;
    n.end_gap_mm = s.end_gap_mm;
    n.distance_m = s.distance_m;
    n.fps = s.fps;
    n.realtime_ratio = s.realtime_ratio;
    n.wall_s = s.wall_s;
    n.frames = s.frames;
    n.from_truth = s.loop_from_truth;
    result.assign(reinterpret_cast<const char*>(&n), sizeof n);
    return true;
}

std::string duration(double s) {
    char buf[32];
    if (s < 90)
        std::snprintf(buf, sizeof buf, "%.0f s", s);
    else
        std::snprintf(buf, sizeof buf, "%d min %02d s", static_cast<int>(s) / 60,
                      static_cast<int>(s) % 60);
    return buf;
}

// The replays still to run: (dataset, cell) of every cell not skipped.
struct Job {
    size_t d, k;
};

// Stores one finished replay and says so on stderr with the time left.
void finish(const SweepOptions& opt, const Job& job, const JobOutcome& o, size_t done, size_t total,
            double elapsed_s, SweepReport& rep) {
    CellResult& r = rep.results[job.d][job.k];
    if (o.ok && o.result.size() == sizeof(CellNumbers)) {
        r.status = CellStatus::kOk;
        std::memcpy(&r.n, o.result.data(), sizeof r.n);
    } else {
        r.status = CellStatus::kFailed;
        r.reason = o.ok ? "no result from the replay" : "the replay failed (" + o.why + ")";
        ++rep.failed;
    }
    if (opt.quiet) return;
    char what[96];
    if (r.status == CellStatus::kOk)
        std::snprintf(what, sizeof what, "loop error %.3f %%, %.0f frames/s", r.n.loop_error_pct,
                      r.n.fps);
    else
        std::snprintf(what, sizeof what, "FAILED: %s", r.reason.c_str());
    const double eta = elapsed_s / static_cast<double>(done) * static_cast<double>(total - done);
    std::fprintf(stderr, "suelo sweep: %zu/%zu %s test %zu (%s): %s; %s elapsed, ETA %s\n", done,
                 total, rep.datasets[job.d].c_str(), job.k + 1,
                 describe_cell(rep.keys, rep.cells[job.k]).c_str(), what,
                 duration(elapsed_s).c_str(), duration(eta).c_str());
}

// Marks the skipped cells and lists the replays to run.
std::vector<Job> plan(SweepReport& rep) {
    std::vector<Job> jobs;
    for (size_t d = 0; d < rep.datasets.size(); ++d)
        for (size_t k = 0; k < rep.cells.size(); ++k) {
            if (rep.cells[k].skipped.empty()) {
                jobs.push_back(Job{d, k});
                continue;
            }
            rep.results[d][k].status = CellStatus::kSkipped;
            rep.results[d][k].reason = rep.cells[k].skipped;
        }
    return jobs;
}

// The least loop error; of equals, the first test (frames/s, measured
// with other replays running, would pick one at random).
void find_best(SweepReport& rep) {
    rep.best.assign(rep.datasets.size(), -1);
    for (size_t d = 0; d < rep.datasets.size(); ++d)
        for (size_t k = 0; k < rep.cells.size(); ++k) {
            const CellResult& r = rep.results[d][k];
            const int b = rep.best[d];
            if (r.status == CellStatus::kOk &&
                (b < 0 || r.n.loop_error_pct < rep.results[d][b].n.loop_error_pct))
                rep.best[d] = static_cast<int>(k);
        }
    double best_mean = 0;
    for (size_t k = 0; k < rep.cells.size(); ++k) {
        double mean = 0;
        if (mean_loop_error(rep, k, mean) && (rep.best_overall < 0 || mean < best_mean)) {
            rep.best_overall = static_cast<int>(k);
            best_mean = mean;
        }
    }
}

}  // namespace

bool mean_loop_error(const SweepReport& rep, size_t cell, double& mean) {
    double sum = 0;
    for (const auto& per_cell : rep.results) {
        if (per_cell[cell].status != CellStatus::kOk) return false;
        sum += per_cell[cell].n.loop_error_pct;
    }
    mean = rep.results.empty() ? 0 : sum / static_cast<double>(rep.results.size());
    return !rep.results.empty();
}

bool grid_within_bounds(const std::vector<SweepAxis>& axes, size_t datasets) {
    size_t replays = datasets;
    for (const SweepAxis& a : axes) {
        if (a.steps.empty()) return true;  // an empty axis: no cell
        if (replays > kMaxSweepReplays / a.steps.size()) {
            std::fprintf(
                stderr,
                "suelo sweep: the grid makes more than %zu replays (datasets x the values "
                "of every --set); give fewer values or fewer datasets, or sweep in parts\n",
                kMaxSweepReplays);
            return false;
        }
        replays *= a.steps.size();
    }
    return true;
}

int run_sweep(const SweepOptions& opt, const Config& base, SweepReport& rep) {
    rep = SweepReport{};
    rep.axes = opt.axes.empty() ? default_sweep_axes() : opt.axes;
    if (!grid_within_bounds(rep.axes, opt.datasets.size())) return 1;
    rep.keys = sweep_keys(rep.axes);
    rep.cells = sweep_cells(base, rep.axes);
    rep.datasets = dataset_labels(opt.datasets);
    rep.results.assign(rep.datasets.size(), std::vector<CellResult>(rep.cells.size()));
    rep.base_cell = find_base_cell(rep.cells, base);
    rep.jobs = opt.jobs;
    if (!datasets_load(opt.datasets)) return 1;
    if (!opt.out.empty() && (!make_dir(opt.out) || !make_dir(opt.out + "/trajectories") ||
                             check_sweep_files(rep.axes, opt.out) != 0))
        return 1;
    const std::vector<Job> jobs = plan(rep);
    hal::LinuxClock clock;
    const hal::TimeNs t0 = clock.now();
    auto elapsed = [&] { return 1e-9 * static_cast<double>(clock.now() - t0); };
    size_t done = 0;
    const int r = run_parallel_jobs(
        jobs.size(), opt.jobs,
        [&](size_t i, std::string& result) {
            return replay_cell(opt, rep, jobs[i].d, jobs[i].k, result);
        },
        [&](size_t i, const JobOutcome& o) {
            finish(opt, jobs[i], o, ++done, jobs.size(), elapsed(), rep);
        });
    rep.wall_s = elapsed();
    rep.ran = true;
    find_best(rep);
    return r < 0 || rep.failed > 0 ? 1 : 0;
}

}  // namespace suelo
