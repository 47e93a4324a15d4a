#include "app/laptop/sweep_report.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

#include "app/svg_plot.h"
#include "base/durable_file.h"

namespace suelo {
namespace {

// Each swept key's column width: its name or its widest value.
std::vector<int> key_widths(const SweepReport& rep) {
    std::vector<int> w;
    for (size_t i = 0; i < rep.keys.size(); ++i) {
        size_t n = rep.keys[i].size();
        for (const SweepCell& c : rep.cells)
            n = std::max(n, c.values[i].size());
        w.push_back(static_cast<int>(n));
    }
    return w;
}

void print_header(const SweepReport& rep, const std::vector<int>& w, FILE* out) {
    std::fprintf(out, "test");
    for (size_t i = 0; i < rep.keys.size(); ++i)
        std::fprintf(out, "  %*s", w[i], rep.keys[i].c_str());
    std::fprintf(out, "  frames/s   realtime  loop error\n");
}

void print_values(const SweepReport& rep, const std::vector<int>& w, size_t k, FILE* out) {
    std::fprintf(out, "%4zu", k + 1);
    for (size_t i = 0; i < rep.keys.size(); ++i)
        std::fprintf(out, "  %*s", w[i], rep.cells[k].values[i].c_str());
}

const char* marks(const SweepReport& rep, size_t k, int best) {
    const bool is_best = best == static_cast<int>(k),
               is_base = rep.base_cell == static_cast<int>(k);
    return is_best && is_base ? "  <- best (the base configuration)"
           : is_best          ? "  <- best"
           : is_base          ? "  (the base configuration)"
                              : "";
}

// A row: the numbers, or why there are none.
void print_row(const SweepReport& rep, const std::vector<int>& w, size_t k, const CellResult& r,
               int best, FILE* out) {
    print_values(rep, w, k, out);
    if (r.status == CellStatus::kOk)
        std::fprintf(out, "  %8.1f  %7.2f %%  %8.3f %%%s\n", r.n.fps, r.n.realtime_ratio,
                     r.n.loop_error_pct, marks(rep, k, best));
    else
        std::fprintf(out, "  %s: %s\n", r.status == CellStatus::kSkipped ? "skipped" : "FAILED",
                     r.reason.c_str());
}

// Table 6.2-style, one dataset.
void print_dataset(const SweepReport& rep, const std::vector<int>& w, size_t d, FILE* out) {
    const CellResult* any = nullptr;
    for (const CellResult& r : rep.results[d])
        if (r.status == CellStatus::kOk && !any) any = &r;
    std::fprintf(out, "\n%s", rep.datasets[d].c_str());
    if (any)
        std::fprintf(out, ": %llu frames, %.3f m driven; loop error (Eq. 6.1) %s", any->n.frames,
                     any->n.distance_m,
                     any->n.from_truth ? "against the ground truth's end"
                                       : "of the estimate's end from its start (no ground truth)");
    std::fprintf(out, "\n");
    print_header(rep, w, out);
    for (size_t k = 0; k < rep.cells.size(); ++k)
        print_row(rep, w, k, rep.results[d][k], rep.best[d], out);
}

// The mean over the datasets of each cell that ran on all of them.
void print_means(const SweepReport& rep, const std::vector<int>& w, FILE* out) {
    std::fprintf(out, "\nmean over the %zu datasets\n", rep.datasets.size());
    print_header(rep, w, out);
    for (size_t k = 0; k < rep.cells.size(); ++k) {
        double err = 0;
        if (!mean_loop_error(rep, k, err)) {
            print_values(rep, w, k, out);
            std::fprintf(out, "  %s\n",
                         rep.cells[k].skipped.empty() ? "did not run on every dataset" : "skipped");
            continue;
        }
        CellResult mean;
        mean.status = CellStatus::kOk;
        for (const auto& per_cell : rep.results) {
            mean.n.fps += per_cell[k].n.fps / static_cast<double>(rep.results.size());
            mean.n.realtime_ratio +=
                per_cell[k].n.realtime_ratio / static_cast<double>(rep.results.size());
        }
        mean.n.loop_error_pct = err;
        print_row(rep, w, k, mean, rep.best_overall, out);
    }
}

void print_summary(const SweepReport& rep, FILE* out) {
    size_t ran = 0, skipped = 0;
    for (const auto& per_cell : rep.results)
        for (const CellResult& r : per_cell) {
            ran += r.status == CellStatus::kOk;
            skipped += r.status == CellStatus::kSkipped;
        }
    std::fprintf(out, "\n");
    double err = 0;
    if (rep.best_overall >= 0 && mean_loop_error(rep, rep.best_overall, err))
        std::fprintf(out, "best          test %d: %s, mean loop error %.3f %%\n",
                     rep.best_overall + 1,
                     describe_cell(rep.keys, rep.cells[rep.best_overall]).c_str(), err);
    else
        std::fprintf(out, "best          none: no test ran on every dataset\n");
    if (rep.base_cell >= 0 && mean_loop_error(rep, rep.base_cell, err))
        std::fprintf(out,
                     "base          test %d (the configuration given), mean loop error %.3f %%\n",
                     rep.base_cell + 1, err);
    std::fprintf(out,
                 "replays       %zu tests x %zu datasets: %zu ran, %zu skipped, %d failed, in %.1f "
                 "s on %d process%s\n",
                 rep.cells.size(), rep.datasets.size(), ran, skipped, rep.failed, rep.wall_s,
                 rep.jobs, rep.jobs == 1 ? "" : "es");
}

// A CSV field, quoted when it holds a comma, a quote or a newline.
std::string csv(const std::string& s) {
    if (s.find_first_of(",\"\n") == std::string::npos) return s;
    std::string q = "\"";
    for (char c : s)
        q += c == '"' ? std::string("\"\"") : std::string(1, c);
    return q + "\"";
}

void write_csv_row(const SweepReport& rep, size_t d, size_t k, FILE* f) {
    const CellResult& r = rep.results[d][k];
    std::fprintf(f, "%s,%zu", csv(rep.datasets[d]).c_str(), k + 1);
    for (const std::string& v : rep.cells[k].values)
        std::fprintf(f, ",%s", csv(v).c_str());
    static const char* kStatus[] = {"ok", "skipped", "failed"};
    std::fprintf(f, ",%s,%s", kStatus[static_cast<int>(r.status)],
                 csv(r.status == CellStatus::kOk ? "" : r.reason).c_str());
    if (r.status == CellStatus::kOk)
        std::fprintf(f, ",%.6f,%.4f,%.6f,%s,%llu,%.3f,%.4f", r.n.loop_error_pct, r.n.end_gap_mm,
                     r.n.distance_m, r.n.from_truth ? "ground_truth" : "start", r.n.frames, r.n.fps,
                     r.n.realtime_ratio);
    else
        std::fprintf(f, ",,,,,,,");
    std::fprintf(f, ",%d,%d\n", rep.best[d] == static_cast<int>(k),
                 rep.best_overall == static_cast<int>(k));
}

bool write_csv(const SweepReport& rep, const std::string& path) {
    // Durably, never over a device or a FIFO (base/durable_file.h).
    DurableFile out;
    std::string error;
    if (!out.open(path, error)) return false;
    FILE* f = out.stream();
    std::fprintf(f, "dataset,test");
    for (const std::string& k : rep.keys)
        std::fprintf(f, ",%s", csv(k).c_str());
    std::fprintf(f,
                 ",status,reason,loop_error_pct,end_gap_mm,distance_m,gap_from,frames,"
                 "frames_per_s,realtime_pct,best,best_overall\n");
    for (size_t d = 0; d < rep.datasets.size(); ++d)
        for (size_t k = 0; k < rep.cells.size(); ++k)
            write_csv_row(rep, d, k, f);
    return out.commit(error);
}

const char* colour(size_t i) {
    static const char* kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e",
                                     "#9467bd", "#8c564b", "#e377c2", "#17becf"};
    return kColours[i % (sizeof kColours / sizeof kColours[0])];
}

// Figs. 6.22 and 6.25: one value of every test, a line per dataset.
bool write_per_test(const SweepReport& rep, const std::string& path, bool fps) {
    std::vector<std::string> tests;
    for (size_t k = 0; k < rep.cells.size(); ++k)
        tests.push_back(std::to_string(k + 1));
    std::vector<ChartLine> lines;
    for (size_t d = 0; d < rep.datasets.size(); ++d) {
        ChartLine l{rep.datasets[d], colour(d), {}, fps ? -1 : rep.best[d]};
        for (const CellResult& r : rep.results[d])
            l.y.push_back(r.status != CellStatus::kOk ? NAN : fps ? r.n.fps : r.n.loop_error_pct);
        lines.push_back(l);
    }
    return write_line_chart_svg(path,
                                fps ? "Frames per second of each test (thesis Eq. 6.2)"
                                    : "Loop error of each test (thesis Eq. 6.1)",
                                "test (the tables' numbering)", fps ? "frames/s" : "loop error, %",
                                tests, lines);
}

// Figs. 6.23/6.24: the loop error at each step of one axis, averaged over
// the tests of the other axes that ran.
bool write_per_step(const SweepReport& rep, size_t axis, const std::string& path) {
    const SweepAxis& a = rep.axes[axis];
    std::string name;
    for (const std::string& k : a.keys)
        name += (name.empty() ? "" : ":") + k;
    std::vector<std::string> steps;
    for (const auto& step : a.steps) {
        std::string label;
        for (const std::string& v : step)
            label += (label.empty() ? "" : ":") + v;
        steps.push_back(label);
    }
    std::vector<ChartLine> lines;
    for (size_t d = 0; d < rep.datasets.size(); ++d) {
        ChartLine l{rep.datasets[d], colour(d), std::vector<double>(steps.size(), 0.0), -1};
        std::vector<int> n(steps.size(), 0);
        for (size_t k = 0; k < rep.cells.size(); ++k)
            if (rep.results[d][k].status == CellStatus::kOk) {
                const size_t s = axis_step(rep.axes, axis, k);
                l.y[s] += rep.results[d][k].n.loop_error_pct;
                ++n[s];
            }
        for (size_t s = 0; s < steps.size(); ++s)
            l.y[s] = n[s] ? l.y[s] / n[s] : NAN;
        lines.push_back(l);
    }
    return write_line_chart_svg(path, "Loop error against " + name + " (mean over the other keys)",
                                name, "loop error, %", steps, lines);
}

// "vo.patch_size:vo.search_area" as a file name part: "vo.patch_size-vo.search_area".
std::string file_part(const SweepAxis& a) {
    std::string s;
    for (const std::string& k : a.keys)
        s += (s.empty() ? "" : "-") + k;
    return s;
}

}  // namespace

void print_sweep_report(const SweepReport& rep, FILE* out) {
    const std::vector<int> w = key_widths(rep);
    for (size_t d = 0; d < rep.datasets.size(); ++d)
        print_dataset(rep, w, d, out);
    if (rep.datasets.size() > 1) print_means(rep, w, out);
    print_summary(rep, out);
}

int check_sweep_files(const std::vector<SweepAxis>& axes, const std::string& dir) {
    std::vector<std::string> files = {dir + "/sweep.csv", dir + "/sweep-error.svg",
                                      dir + "/sweep-fps.svg"};
    for (const SweepAxis& a : axes)
        if (a.steps.size() >= 2) files.push_back(dir + "/sweep-" + file_part(a) + ".svg");
    for (const std::string& f : files) {
        std::string error;
        if (check_output_path(f, error)) continue;
        std::fprintf(stderr, "suelo sweep: --out %s\n", error.c_str());
        return 1;
    }
    return 0;
}

bool write_sweep_files(const SweepReport& rep, const std::string& dir) {
    std::vector<std::string> written;
    auto wrote = [&](bool ok, const std::string& path) {
        if (!ok)
            std::fprintf(stderr, "suelo sweep: %s: cannot write: %s\n", path.c_str(),
                         std::strerror(errno));
        else
            written.push_back(path);
        return ok;
    };
    bool ok = wrote(write_csv(rep, dir + "/sweep.csv"), dir + "/sweep.csv");
    ok =
        wrote(write_per_test(rep, dir + "/sweep-error.svg", false), dir + "/sweep-error.svg") && ok;
    ok = wrote(write_per_test(rep, dir + "/sweep-fps.svg", true), dir + "/sweep-fps.svg") && ok;
    for (size_t a = 0; a < rep.axes.size(); ++a) {
        if (rep.axes[a].steps.size() < 2) continue;
        const std::string path = dir + "/sweep-" + file_part(rep.axes[a]) + ".svg";
        ok = wrote(write_per_step(rep, a, path), path) && ok;
    }
    for (const std::string& p : written)
        std::printf("wrote         %s\n", p.c_str());
    return ok;
}

}  // namespace suelo
