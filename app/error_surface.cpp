#include "app/error_surface.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "app/svg_plot.h"
#include "dataset/euroc_dataset.h"
#include "drivers/mjpeg_decoder.h"
#include "vo/flat_field.h"
#include "vo/kernels.h"
#include "vo/patch_selector.h"
#include "vo/patch_tracker.h"

namespace suelo {
namespace {

bool load_frame(const hal::EurocDataset& ds, size_t k, drivers::MjpegDecoder& dec,
                const vo::FlatField& flat, vo::Image& img) {
    const std::string& path = ds.frames[k].path;
    FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) {
        std::fprintf(stderr, "suelo error-surface: %s: %s\n", path.c_str(), std::strerror(errno));
        return false;
    }
    std::vector<uint8_t> bytes;
    uint8_t buf[65536];
    size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, f)) > 0)
        bytes.insert(bytes.end(), buf, buf + n);
    std::fclose(f);
    if (dec.decode(bytes.data(), bytes.size(), img.data()) != 0) {
        std::fprintf(stderr, "suelo error-surface: %s: %s\n", path.c_str(), dec.last_error());
        return false;
    }
    flat.apply(img.data());
    return true;
}

// The --patch given, or the best conditioned one selection picks in frame
// K-1. False when there is none usable (reported).
bool choose_patch(const ErrorSurfaceOptions& opt, const Config& cfg, const hal::EurocDataset& ds,
                  const vo::Image& a, vo::Patch& patch) {
    const int m = cfg.vo.patch_size, r = (cfg.vo.search_area - m) / 2;
    if (opt.have_patch) {
        patch = vo::score_patch(a.view(), opt.patch_x, opt.patch_y, m, cfg.vo.sobel_threshold);
        if (opt.patch_x - r < 1 || opt.patch_y - r < 1 || opt.patch_x + m + r >= ds.width ||
            opt.patch_y + m + r >= ds.height) {
            std::fprintf(stderr,
                         "suelo error-surface: --patch %d,%d: the patch and its +/-%d px search "
                         "must lie inside the %dx%d image\n",
                         opt.patch_x, opt.patch_y, r, ds.width, ds.height);
            return false;
        }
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

// What the aligner makes of it (no prediction, as in the thesis tool).
vo::Track align(const vo::Image& a, const vo::Image& b, const vo::Patch& patch, int m, int r) {
    vo::Image a1(a.width() / 2, a.height() / 2), b1(b.width() / 2, b.height() / 2);
    vo::downsample2(a.view(), a1.data(), a1.width());
    vo::downsample2(b.view(), b1.data(), b1.width());
    vo::TrackerParams tp;
    tp.patch = m;
    tp.coarse_radius = r / 2;
    return vo::track_patch(vo::Pyramid{a.view(), a1.view()}, vo::Pyramid{b.view(), b1.view()},
                           patch, 0, 0, tp);
}

// The report on stdout and the SVG with the aligner's optimum marked (the
// surface's minimum when the aligner's is off the grid).
bool report(const ErrorSurfaceOptions& opt, const vo::Patch& patch, int m, int r,
            const std::vector<double>& cost, int best, const vo::Track& t) {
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
    const int mx = static_cast<int>(std::lround(t.dx)) + r,
              my = static_cast<int>(std::lround(t.dy)) + r;
    const bool on_grid = mx >= 0 && my >= 0 && mx < side && my < side;
    char title[200];
    std::snprintf(title, sizeof title, "SSD of patch (%d,%d) between frames %d and %d", patch.x,
                  patch.y, opt.frame - 1, opt.frame);
    if (!write_surface_svg(opt.out, title, cost, side, side, on_grid ? mx : best % side,
                           on_grid ? my : best / side, on_grid ? t.dx - std::lround(t.dx) : 0.0,
                           on_grid ? t.dy - std::lround(t.dy) : 0.0)) {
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
    if (!load_frame(ds, opt.frame - 1, dec, flat, a) || !load_frame(ds, opt.frame, dec, flat, b))
        return 1;
    const int m = cfg.vo.patch_size, r = (cfg.vo.search_area - m) / 2;
    vo::Patch patch;
    if (!choose_patch(opt, cfg, ds, a, patch)) return 1;
    std::vector<double> cost;
    const int best = ssd_surface(a, b, patch, m, r, cost);
    return report(opt, patch, m, r, cost, best, align(a, b, patch, m, r)) ? 0 : 1;
}

}  // namespace suelo
