// `suelo sweep DATASET...`: the thesis's parameter study (Tables 6.2-6.6,
// Figs. 6.22-6.25) on any datasets: every cell of a grid of configuration
// values (app/laptop/sweep_grid.h) replayed on every dataset, in parallel child
// processes, each scored by its loop error (Eq. 6.1), frames/s (Eq. 6.2)
// and real-time ratio (Eq. 6.3); the tables on stdout, the best cell
// marked, and with --out the CSV, the plots and the trajectories.
#pragma once

#include <string>
#include <vector>

#include "app/laptop/sweep_grid.h"
#include "firmware/config/config.h"

namespace suelo {

struct SweepOptions {
    std::vector<std::string> datasets;
    std::vector<SweepAxis> axes;  // empty: default_sweep_axes()
    int jobs = 1;                 // replays at once
    std::string out;              // directory for sweep.csv, the SVGs, trajectories/; "": none
    bool quiet = false;           // no progress on stderr
};

enum class CellStatus { kOk, kSkipped, kFailed };

// What one replay measured (sent back from its child process as bytes).
struct CellNumbers {
    double loop_error_pct = 0;  // Eq. 6.1
    double end_gap_mm = 0;
    double distance_m = 0;
    double fps = 0;             // Eq. 6.2
    double realtime_ratio = 0;  // Eq. 6.3, percent
    double wall_s = 0;
    unsigned long long frames = 0;
    bool from_truth = false;  // the gap is against the ground truth's end
};

// One cell on one dataset.
struct CellResult {
    CellStatus status = CellStatus::kFailed;
    std::string reason = "not run";  // skipped or failed: why
    CellNumbers n;
};

struct SweepReport {
    std::vector<SweepAxis> axes;
    std::vector<std::string> keys;                 // the swept keys: table columns
    std::vector<SweepCell> cells;                  // test k + 1 is cells[k]
    std::vector<std::string> datasets;             // labels (the directories' names)
    std::vector<std::vector<CellResult>> results;  // [dataset][cell]
    std::vector<int> best;  // per dataset: the cell with the least loop error, -1: none
    int best_overall = -1;  // least mean loop error over the datasets, -1: none
    bool ran = false;       // the replays were run (the tables can be printed)
    int base_cell = -1;     // the cell that is the base configuration, -1: none
    int jobs = 1;
    int failed = 0;  // replays that failed
    double wall_s = 0;
};

// The most replays (datasets x cells) one sweep runs: about a day of two
// cores at half a minute a replay. A larger grid is refused before anything
// is planned, with the count (grid_within_bounds, which says so on stderr).
constexpr size_t kMaxSweepReplays = 5000;
bool grid_within_bounds(const std::vector<SweepAxis>& axes, size_t datasets);

// Runs the sweep; progress on stderr; with opt.out, the trajectories go to
// OUT/trajectories/<dataset>-<test>.tum (app/sweep_report.h writes the
// rest). Returns 0 when every cell that could run did (skipped cells are
// not failures), 1 when a dataset cannot be loaded, the directory cannot be
// made or a replay failed (reported; the report holds every result).
int run_sweep(const SweepOptions& opt, const Config& base, SweepReport& report);

// The mean loop error of a cell over the datasets, false when it did not
// run on all of them.
bool mean_loop_error(const SweepReport& report, size_t cell, double& mean);

}  // namespace suelo
