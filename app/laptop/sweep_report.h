// What `suelo sweep` shows: the thesis's tables (Tables 6.2-6.6: one per
// dataset, a row per test, the swept values, frames/s, real-time ratio and
// loop error), the mean over the datasets, the best cell marked; and with
// --out, sweep.csv and the figures (Figs. 6.22-6.25).
#pragma once

#include <cstdio>
#include <string>

#include "app/laptop/sweep.h"

namespace suelo {

void print_sweep_report(const SweepReport& report, FILE* out);

// DIR/sweep.csv: one row per dataset and test, columns
//   dataset,test,<each swept key>,status,reason,loop_error_pct,end_gap_mm,
//   distance_m,gap_from,frames,frames_per_s,realtime_pct,best,best_overall
// DIR/sweep-error.svg (Fig. 6.22: loop error per test, a line per dataset),
// DIR/sweep-fps.svg (Fig. 6.25: frames/s per test), and for each axis with
// more than one step DIR/sweep-<keys>.svg (Figs. 6.23, 6.24: the loop error
// at each of its steps, averaged over the other axes). False when a file
// cannot be written (reported).
bool write_sweep_files(const SweepReport& report, const std::string& dir);
// The files write_sweep_files() writes in dir, checked before the sweep
// runs (a FIFO there was found after every replay): 0, or 1 (reported).
int check_sweep_files(const std::vector<SweepAxis>& axes, const std::string& dir);

}  // namespace suelo
