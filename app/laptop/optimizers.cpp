#include "app/laptop/optimizers.h"

#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <random>
#include <vector>

#include "app/dataset_frames.h"
#include "app/svg_plot.h"
#include "base/durable_file.h"
#include "firmware/robot/pipeline_config.h"
#include "vo/aligners.h"
#include "vo/kernels.h"

namespace suelo {
namespace {

using Clock = std::chrono::steady_clock;

// This thread's CPU time: what an alignment costs, whoever else shares the
// cores (wall time would charge it their slices).
int64_t thread_ns() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

// One row of the table: a method on a cost, and what it did.
struct Row {
    vo::Aligner method = vo::Aligner::kDefault;
    vo::AlignCost cost = vo::AlignCost::kZeroMean;
    int tries[kOffsetCount] = {}, hits[kOffsetCount] = {};
    int bright_tries = 0, bright_hits = 0;
    int converged = 0;           // runs the method itself called converged
    std::vector<double> errors;  // of the successes, px
    double iterations = 0, evaluations = 0, ns = 0;
    int runs = 0;
};

std::vector<Row> make_rows() {
    std::vector<Row> rows(1);
    rows[0].method = vo::Aligner::kDefault;
    rows[0].cost = vo::AlignCost::kZeroMean;
    for (int m = 1; m < vo::kAlignerCount; ++m)
        for (vo::AlignCost c : {vo::AlignCost::kZeroMean, vo::AlignCost::kSsd}) {
            rows.emplace_back();
            rows.back().method = static_cast<vo::Aligner>(m);
            rows.back().cost = c;
        }
    return rows;
}

// A pair of frames with a known shift t between them, both resampled from
// the recorded frame with a Lanczos-3 kernel (sharp, and its phase true to
// a few thousandths of a pixel on these textures, where bilinear resampling
// would both blur and bias): the template frame at s0, the next at s0 + t,
// s0's fraction chosen so that the two kernels are mirror images (fraction
// f and 1 - f per axis), equally smoothing as two real frames are. Each
// gets its own seeded Gaussian noise; `bright` is the next frame with the
// brightness step. All with their half-resolution levels.
struct Frames {
    vo::Image src, tmpl, tmpl1, next, next1, bright, bright1;
    std::vector<double> rows;  // the horizontal pass, w x h
};

// The template frame's offset for a shift t along one axis.
double mirror_offset(double t) {
    return 0.5 * (1.0 - (t - std::floor(t)));
}

// The six taps of out(u) = src(u - s) along one axis: out(u) = sum_k
// w[k] src(u + first + k), k = 0..5.
struct Taps {
    int first;
    double w[6];
};

Taps lanczos3(double s) {
    const double g = -s, ig = std::floor(g), f = g - ig;
    Taps t{static_cast<int>(ig) - 2, {}};
    double sum = 0;
    for (int k = 0; k < 6; ++k) {
        const double x = (k - 2) - f;
        const double px = M_PI * x;
        t.w[k] = std::fabs(x) < 1e-9 ? 1.0 : 3.0 * std::sin(px) * std::sin(px / 3) / (px * px);
        sum += t.w[k];
    }
    for (double& w : t.w)
        w /= sum;
    return t;
}

// out(u) = src(u - s) + noise, and out2 the same plus `step` (when given).
void resample(Frames& f, double sx, double sy, std::normal_distribution<double>& noise,
              std::mt19937_64& rng, vo::Image& out, vo::Image* out2, int step) {
    const int w = f.src.width(), h = f.src.height();
    const Taps tx = lanczos3(sx), ty = lanczos3(sy);
    f.rows.resize(static_cast<size_t>(w) * h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            double v = 0;
            for (int k = 0; k < 6; ++k)
                v += tx.w[k] * f.src.view().at(std::clamp(x + tx.first + k, 0, w - 1), y);
            f.rows[static_cast<size_t>(y) * w + x] = v;
        }
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            double v = noise(rng);
            for (int k = 0; k < 6; ++k)
                v += ty.w[k] *
                     f.rows[static_cast<size_t>(std::clamp(y + ty.first + k, 0, h - 1)) * w + x];
            const long q = std::lround(v);
            out.row(y)[x] = static_cast<uint8_t>(std::clamp(q, 0L, 255L));
            if (out2) out2->row(y)[x] = static_cast<uint8_t>(std::clamp(q + step, 0L, 255L));
        }
}

void make_pair(Frames& f, double tx, double ty, std::mt19937_64& rng) {
    std::normal_distribution<double> noise(0.0, kNoiseGrey);
    const double sx = mirror_offset(tx), sy = mirror_offset(ty);
    resample(f, sx, sy, noise, rng, f.tmpl, nullptr, 0);
    resample(f, sx + tx, sy + ty, noise, rng, f.next, &f.bright, kBrightnessStep);
    vo::downsample2(f.tmpl.view(), f.tmpl1.data(), f.tmpl1.width());
    vo::downsample2(f.next.view(), f.next1.data(), f.next1.width());
    vo::downsample2(f.bright.view(), f.bright1.data(), f.bright1.width());
}

// Up to n of the patches selection picks, spread over its ranking (it
// sorts best conditioned first).
std::vector<vo::Patch> pick_patches(const vo::Image& img, const vo::SelectorParams& sp, int n,
                                    int margin) {
    vo::PatchSet set;
    vo::select_patches(img.view(), sp, margin, set);
    std::vector<vo::Patch> out;
    const int k = std::min(n, set.count);
    for (int i = 0; i < k; ++i)
        out.push_back(set.patches[static_cast<size_t>(i) * set.count / k]);
    return out;
}

// One alignment, timed; offset index -1 is a brightness-step trial.
void run_one(Row& row, const vo::AlignProblem& prob, vo::AlignParams p, double tx, double ty,
             int offset_index, vo::AlignScratch& scratch) {
    p.cost = row.cost;
    const int64_t t0 = thread_ns();
    const vo::AlignResult r = vo::align_patch(row.method, prob, p, scratch);
    const double ns = static_cast<double>(thread_ns() - t0);
    const double err = std::hypot(r.dx - tx, r.dy - ty);
    const bool hit = err < kSuccessPx;  // NaN is a miss
    if (offset_index < 0) {
        ++row.bright_tries;
        row.bright_hits += hit;
        return;
    }
    ++row.tries[offset_index];
    row.hits[offset_index] += hit;
    if (hit) row.errors.push_back(err);
    row.converged += r.converged();
    row.iterations += r.iterations;
    row.evaluations += r.evaluations;
    row.ns += ns;
    ++row.runs;
}

struct Sampler {
    std::mt19937_64 rng;
    uint32_t seed;
    uint32_t trial = 0;  // with seed, seeds the swarm of each alignment
};

// Every row on one patch: from each offset into the shifted frame, and from
// the small ones into the brightened frame.
void run_patch(std::vector<Row>& rows, const Frames& f, const vo::Patch& patch, int m, double tx,
               double ty, vo::AlignParams p, Sampler& smp, vo::AlignScratch& scratch) {
    std::uniform_real_distribution<double> angle(0.0, 2 * M_PI);
    for (int oi = 0; oi < kOffsetCount; ++oi) {
        const double a = angle(smp.rng);
        vo::AlignProblem prob{vo::Pyramid{f.tmpl.view(), f.tmpl1.view()},
                              vo::Pyramid{f.next.view(), f.next1.view()},
                              patch.x,
                              patch.y,
                              m,
                              tx + kOffsets[oi] * std::cos(a),
                              ty + kOffsets[oi] * std::sin(a),
                              0};
        p.seed = smp.seed * 1000003u + smp.trial++;
        for (Row& row : rows)
            run_one(row, prob, p, tx, ty, oi, scratch);
        if (kOffsets[oi] > 3) continue;
        prob.cur = vo::Pyramid{f.bright.view(), f.bright1.view()};
        for (Row& row : rows)
            run_one(row, prob, p, tx, ty, -1, scratch);
    }
}

double percentile(std::vector<double> v, double q) {
    if (v.empty()) return NAN;
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<size_t>(q * v.size()))];
}

double percent(int hits, int tries) {
    return tries ? 100.0 * hits / tries : NAN;
}

std::string label(const Row& r) {
    return std::string(vo::aligner_name(r.method)) + " (" + vo::align_cost_name(r.cost) + ")";
}

void print_table(const std::vector<Row>& rows) {
    std::printf("%-22s %-10s %-39s  %-13s  %-5s %-12s  %7s  %6s\n", "", "",
                "success % from an offset of (px)", "error (px)", "conv", "mean", "us per",
                "bright");
    std::printf("%-22s %-10s", "aligner", "cost");
    for (int o : kOffsets)
        std::printf(" %4d", o);
    std::printf("  %6s %6s  %5s %5s %6s  %7s  %6s\n", "median", "p90", "%", "iter", "evals",
                "patch", "0-3 px");
    for (const Row& r : rows) {
        std::printf("%-22s %-10s", vo::aligner_name(r.method), vo::align_cost_name(r.cost));
        for (int i = 0; i < kOffsetCount; ++i)
            std::printf(" %4.0f", percent(r.hits[i], r.tries[i]));
        const double n = std::max(1, r.runs);
        std::printf("  %6.3f %6.3f  %5.0f %5.1f %6.0f  %7.1f  %6.0f\n", percentile(r.errors, 0.5),
                    percentile(r.errors, 0.9), percent(r.converged, r.runs), r.iterations / n,
                    r.evaluations / n, r.ns / n / 1e3, percent(r.bright_hits, r.bright_tries));
    }
}

const char* colour(vo::Aligner a) {
    static const char* const kColours[vo::kAlignerCount] = {
        "black", "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b"};
    return kColours[static_cast<int>(a)];
}

// Success against the offset, and the median error against the time: one
// line (one dot) per row, SSD dashed. False when a file cannot be written.
bool write_charts(const std::vector<Row>& rows, const std::string& dir, std::string& failed) {
    std::vector<Series> success, cost;
    for (const Row& r : rows) {
        Series s{label(r), colour(r.method), {}, r.cost == vo::AlignCost::kSsd};
        for (int i = 0; i < kOffsetCount; ++i)
            s.points.push_back(
                XY{static_cast<double>(kOffsets[i]), percent(r.hits[i], r.tries[i])});
        success.push_back(s);
        const double err = percentile(r.errors, 0.5);
        s.points.clear();
        if (std::isfinite(err)) s.points.push_back(XY{r.ns / std::max(1, r.runs) / 1e3, err});
        cost.push_back(s);
    }
    const std::string a = dir + "/optimizers-success.svg", b = dir + "/optimizers-error-time.svg";
    if (!write_chart_svg(a, "Aligners: success (error < 0.5 px) against the start offset",
                         ChartAxes{"start offset from the truth (px)", "success (%)", false},
                         success)) {
        failed = a;
        return false;
    }
    if (!write_chart_svg(b, "Aligners: median sub-pixel error against time per patch",
                         ChartAxes{"CPU time per patch (us, host)", "median error (px)", true},
                         cost)) {
        failed = b;
        return false;
    }
    std::printf("plots         %s %s\n", a.c_str(), b.c_str());
    return true;
}

// The frames sampled: `n` spread over the dataset.
std::vector<size_t> sample_frames(size_t total, int n) {
    std::vector<size_t> out;
    const size_t k = std::min<size_t>(total, static_cast<size_t>(n));
    for (size_t i = 0; i < k; ++i)
        out.push_back((2 * i + 1) * total / (2 * k));
    return out;
}

// Room around each patch for every start and window (2.9 + 15 px off,
// +/-16 px searched, a 2-pixel sampling border).
constexpr int kMargin = 37;

}  // namespace

namespace {

// The files it will write, checked before the work (a FIFO there was found
// only after every alignment had run). False, printed, when one cannot be.
bool check_chart_outputs(const OptimizersOptions& opt) {
    std::string error;
    for (const char* name : {"/optimizers-success.svg", "/optimizers-error-time.svg"}) {
        if (opt.out.empty()) break;
        if (!check_output_path(opt.out + name, error)) {
            std::fprintf(stderr, "suelo optimizers: --out %s\n", error.c_str());
            return false;
        }
    }
    return true;
}

// What every sampled frame's patches are aligned with, made once.
struct AlignSetup {
    vo::VoParams vp;
    vo::AlignParams ap;
    drivers::MjpegDecoder dec;
    vo::FlatField flat;
    Frames f;
    std::unique_ptr<vo::AlignScratch> scratch = std::make_unique<vo::AlignScratch>();

    AlignSetup(const hal::EurocDataset& ds, const Config& cfg)
        : vp(pipeline_params(cfg, ds.camera, ds.width, ds.height, false).vo),
          dec(ds.width, ds.height, cfg.camera.jpeg_fast_idct),
          flat(ds.camera, ds.width, ds.height, cfg.camera.vignetting_exponent),
          f{vo::Image(ds.width, ds.height),         vo::Image(ds.width, ds.height),
            vo::Image(ds.width / 2, ds.height / 2), vo::Image(ds.width, ds.height),
            vo::Image(ds.width / 2, ds.height / 2), vo::Image(ds.width, ds.height),
            vo::Image(ds.width / 2, ds.height / 2), {}} {
        ap.tracker = vp.tracker;
        ap.default_cost = false;  // not timed
    }
};

// Every sampled frame: its shifted pair made, its patches picked and each
// aligned by every row. The patches aligned, or -1 (printed) when a frame
// cannot be loaded.
int align_frames(const OptimizersOptions& opt, const hal::EurocDataset& ds, AlignSetup& a,
                 const std::vector<size_t>& frames, std::vector<Row>& rows) {
    Sampler smp{std::mt19937_64(opt.seed), opt.seed};
    std::uniform_real_distribution<double> shift(-2.0, 2.0);
    int patches = 0;
    for (size_t i = 0; i < frames.size(); ++i) {
        if (!load_dataset_frame(ds, frames[i], a.dec, a.flat, a.f.src, "optimizers")) return -1;
        const double tx = shift(smp.rng), ty = shift(smp.rng);
        make_pair(a.f, tx, ty, smp.rng);
        const auto picked = pick_patches(a.f.tmpl, a.vp.selector, opt.patches, kMargin);
        for (const vo::Patch& patch : picked)
            run_patch(rows, a.f, patch, a.vp.selector.patch, tx, ty, a.ap, smp, *a.scratch);
        patches += static_cast<int>(picked.size());
        std::fprintf(stderr,
                     "suelo optimizers: frame %zu/%zu (#%zu), %zu patches, true shift %.2f,%.2f\n",
                     i + 1, frames.size(), frames[i], picked.size(), tx, ty);
    }
    return patches;
}

void print_summary(const std::vector<Row>& rows, int patches, size_t frames, double seconds) {
    std::printf(
        "summary       %d patches from %zu frames, %d starts each (+%d with a %+d grey step), "
        "%zu aligners x costs: %.0f alignments in %.1f s\n",
        patches, frames, kOffsetCount, 4, kBrightnessStep, rows.size(),
        static_cast<double>(rows[0].runs + rows[0].bright_tries) * rows.size(), seconds);
    std::printf(
        "              success: error < %.1f px of the truth (a random shift within +/-2 px, "
        "Lanczos-resampled, noise %.0f grey); conv: the method's own verdict; time: CPU\n",
        kSuccessPx, kNoiseGrey);
}

}  // namespace

int run_optimizers(const OptimizersOptions& opt, const Config& cfg) {
    hal::EurocDataset ds;
    std::string error;
    if (!hal::load_euroc(opt.dataset, ds, error)) {
        std::fprintf(stderr, "suelo optimizers: %s\n", error.c_str());
        return 1;
    }
    if (!check_chart_outputs(opt)) return 1;
    AlignSetup setup(ds, cfg);
    std::vector<Row> rows = make_rows();
    const auto t0 = Clock::now();
    const std::vector<size_t> frames = sample_frames(ds.frames.size(), opt.frames);
    const int patches = align_frames(opt, ds, setup, frames, rows);
    if (patches < 0) return 1;
    if (patches == 0) {
        std::fprintf(stderr, "suelo optimizers: no patch passed selection in %zu frames\n",
                     frames.size());
        return 1;
    }
    print_table(rows);
    print_summary(rows, patches, frames.size(),
                  std::chrono::duration<double>(Clock::now() - t0).count());
    std::string failed;
    if (!write_charts(rows, opt.out, failed)) {
        std::fprintf(stderr, "suelo optimizers: %s: cannot write: %s\n", failed.c_str(),
                     std::strerror(errno));
        return 1;
    }
    return 0;
}

}  // namespace suelo
