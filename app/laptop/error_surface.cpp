#include "app/laptop/error_surface.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "app/dataset_frames.h"
#include "app/svg_plot.h"
#include "dataset/euroc_dataset.h"
#include "drivers/mjpeg_decoder.h"
#include "vo/aligners.h"
#include "vo/flat_field.h"
#include "vo/kernels.h"
#include "vo/patch_selector.h"
#include "vo/patch_tracker.h"

namespace suelo {
namespace {

// The --patch given, or the best conditioned one selection picks in frame
// K-1. False when there is none usable (reported).
bool choose_patch(const ErrorSurfaceOptions& opt, const Config& cfg, const hal::EurocDataset& ds,
                  const vo::Image& a, vo::Patch& patch) {
    const int m = cfg.vo.patch_size, r = (cfg.vo.search_area - m) / 2;
    if (opt.have_patch) {
        // Bounds first, in 64 bits (--patch takes any int): the patch is
        // scored from the image only once it lies inside it.
        const long long x = opt.patch_x, y = opt.patch_y;
        if (x - r < 1 || y - r < 1 || x + m + r >= ds.width || y + m + r >= ds.height) {
            std::fprintf(stderr,
                         "suelo error-surface: --patch %d,%d: the patch and its +/-%d px search "
                         "must lie inside the %dx%d image\n",
                         opt.patch_x, opt.patch_y, r, ds.width, ds.height);
            return false;
        }
        patch = vo::score_patch(a.view(), opt.patch_x, opt.patch_y, m, cfg.vo.sobel_threshold);
        return true;
    }
    vo::SelectorParams sp;
    sp.patch = m;
    sp.area = cfg.vo.search_area;
    sp.sobel_threshold = cfg.vo.sobel_threshold;
    sp.min_edge_pixels = cfg.vo.min_edge_pixels;
    sp.min_eigen = cfg.vo.min_eigen;
    vo::PatchSet set;
    vo::select_patches(a.view(), sp, r + 2, set);
    if (set.count == 0) {
        std::fprintf(stderr, "suelo error-surface: frame %d has no patch passing selection\n",
                     opt.frame - 1);
        return false;
    }
    patch = set.patches[0];
    std::printf("selected %d patches; using the best conditioned one\n", set.count);
    return true;
}

// SSD over the whole search area +/-r at full resolution (Eq. 5.17), row by
// row of shifts; the index of the minimum.
int ssd_surface(const vo::Image& a, const vo::Image& b, const vo::Patch& patch, int m, int r,
                std::vector<double>& cost) {
    const int side = 2 * r + 1;
    cost.assign(static_cast<size_t>(side) * side, 0.0);
    int best = 0;
    for (int dy = -r; dy <= r; ++dy)
        for (int dx = -r; dx <= r; ++dx) {
            double ssd = 0;
            for (int y = 0; y < m; ++y) {
                const uint8_t* pa = a.view().row(patch.y + y) + patch.x;
                const uint8_t* pb = b.view().row(patch.y + y + dy) + patch.x + dx;
                for (int x = 0; x < m; ++x) {
                    const double d = static_cast<double>(pb[x]) - pa[x];
                    ssd += d * d;
                }
            }
            const size_t i = static_cast<size_t>(dy + r) * side + (dx + r);
            cost[i] = ssd;
            if (ssd < cost[static_cast<size_t>(best)]) best = static_cast<int>(i);
        }
    return best;
}

vo::TrackerParams tracker(int m, int r) {
    vo::TrackerParams tp;
    tp.patch = m;
    tp.coarse_radius = r / 2;
    return tp;
}

// What the aligner makes of it (no prediction, as in the thesis tool).
vo::Track align(const vo::Pyramid& a, const vo::Pyramid& b, const vo::Patch& patch, int m, int r) {
    return vo::track_patch(a, b, patch, 0, 0, tracker(m, r));
}

// Every aligner's way from no shift to its optimum, on the SSD the surface
// shows (the default: its own zero-mean search and refinement), in the
// surface's cells; each one's answer as a line of the report.
std::vector<Series> aligner_paths(const vo::Pyramid& a, const vo::Pyramid& b,
                                  const vo::Patch& patch, int m, int r, std::string& lines) {
    static const char* const kColours[vo::kAlignerCount] = {
        "red", "#1f77b4", "#ff7f0e", "#2ca02c", "#e377c2", "#9467bd", "#00e5ff"};
    vo::AlignParams p;
    p.cost = vo::AlignCost::kSsd;
    p.radius = std::min(r, vo::kMaxAlignRadius);
    p.tracker = tracker(m, r);
    auto scratch = std::make_unique<vo::AlignScratch>();
    std::vector<Series> out;
    for (int i = 0; i < vo::kAlignerCount; ++i) {
        const auto method = static_cast<vo::Aligner>(i);
        vo::AlignPath path;
        const vo::AlignResult res = vo::align_patch(
            method, vo::AlignProblem{a, b, patch.x, patch.y, m, 0.0, 0.0, 0}, p, *scratch, &path);
        char line[200];
        std::snprintf(line, sizeof line,
                      "path          %-22s %-13s shift %7.3f,%7.3f  cost %8.1f  %3d iterations  "
                      "%5d evaluations\n",
                      vo::aligner_name(method), vo::align_status_name(res.status), res.dx, res.dy,
                      res.cost, res.iterations, res.evaluations);
        lines += line;
        Series s{vo::aligner_name(method), kColours[i], {}};
        for (int k = 0; k < path.count; ++k)
            s.points.push_back(XY{path.x[k] + r, path.y[k] + r});
        out.push_back(s);
    }
    return out;
}

// The report on stdout and the SVG with the aligner's optimum marked (the
// surface's minimum when the aligner's is off the grid).
bool report(const ErrorSurfaceOptions& opt, const vo::Patch& patch, int m, int r,
            const std::vector<double>& cost, int best, const vo::Track& t,
            const std::vector<Series>& paths, const std::string& path_lines) {
    const int side = 2 * r + 1;
    static const char* kStatus[] = {
        "ok",           "out of bounds", "ambiguous",   "no convergence",
        "bad residual", "degenerate",    "inconsistent"};
    std::printf(
        "patch         top-left %d,%d, %dx%d, edge pixels %d (Eq. 5.16), min eigenvalue %.1f\n",
        patch.x, patch.y, m, m, patch.edge_pixels, patch.min_eigen);
    std::printf("surface       +/-%d px, SSD minimum %.0f at shift %d,%d\n", r, cost[best],
                best % side - r, best / side - r);
    std::printf("aligner       %s, shift %.3f,%.3f px, residual %.2f\n",
                kStatus[static_cast<int>(t.status)], t.dx, t.dy, t.residual);
    std::fputs(path_lines.c_str(), stdout);
    const int mx = static_cast<int>(std::lround(t.dx)) + r,
              my = static_cast<int>(std::lround(t.dy)) + r;
    const bool on_grid = mx >= 0 && my >= 0 && mx < side && my < side;
    char title[200];
    std::snprintf(title, sizeof title, "SSD of patch (%d,%d) between frames %d and %d", patch.x,
                  patch.y, opt.frame - 1, opt.frame);
    if (!write_surface_svg(opt.out, title, cost, side, side, on_grid ? mx : best % side,
                           on_grid ? my : best / side, on_grid ? t.dx - std::lround(t.dx) : 0.0,
                           on_grid ? t.dy - std::lround(t.dy) : 0.0, paths)) {
        std::fprintf(stderr, "suelo error-surface: %s: cannot write: %s\n", opt.out.c_str(),
                     std::strerror(errno));
        return false;
    }
    std::printf("plot          %s\n", opt.out.c_str());
    return true;
}

}  // namespace

int run_error_surface(const ErrorSurfaceOptions& opt, const Config& cfg) {
    hal::EurocDataset ds;
    std::string error;
    if (!hal::load_euroc(opt.dataset, ds, error)) {
        std::fprintf(stderr, "suelo error-surface: %s\n", error.c_str());
        return 1;
    }
    if (opt.frame < 1 || static_cast<size_t>(opt.frame) >= ds.frames.size()) {
        std::fprintf(stderr, "suelo error-surface: --frame %d: the dataset has frames 1..%zu\n",
                     opt.frame, ds.frames.size() - 1);
        return 1;
    }
    drivers::MjpegDecoder dec(ds.width, ds.height, cfg.camera.jpeg_fast_idct);
    const vo::FlatField flat(ds.camera, ds.width, ds.height, cfg.camera.vignetting_exponent);
    vo::Image a(ds.width, ds.height), b(ds.width, ds.height);
    if (!load_dataset_frame(ds, opt.frame - 1, dec, flat, a, "error-surface") ||
        !load_dataset_frame(ds, opt.frame, dec, flat, b, "error-surface"))
        return 1;
    const int m = cfg.vo.patch_size, r = (cfg.vo.search_area - m) / 2;
    vo::Patch patch;
    if (!choose_patch(opt, cfg, ds, a, patch)) return 1;
    std::vector<double> cost;
    const int best = ssd_surface(a, b, patch, m, r, cost);
    vo::Image a1(a.width() / 2, a.height() / 2), b1(b.width() / 2, b.height() / 2);
    vo::downsample2(a.view(), a1.data(), a1.width());
    vo::downsample2(b.view(), b1.data(), b1.width());
    const vo::Pyramid pa{a.view(), a1.view()}, pb{b.view(), b1.view()};
    const vo::Track t = align(pa, pb, patch, m, r);
    std::string lines;
    const std::vector<Series> paths =
        opt.paths ? aligner_paths(pa, pb, patch, m, r, lines) : std::vector<Series>{};
    return report(opt, patch, m, r, cost, best, t, paths, lines) ? 0 : 1;
}

}  // namespace suelo
