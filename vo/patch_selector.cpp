#include "vo/patch_selector.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "vo/kernels.h"

namespace suelo::vo {

Patch score_patch(const ImageView& img, int x0, int y0, int m, int delta) {
    Patch p;
    p.x = x0;
    p.y = y0;
    int count = 0;
    int64_t sums[3];
    sobel_stats(img.row(y0) + x0, img.stride, m, delta, &count, sums);
    const int64_t sxx = sums[0], syy = sums[1], sxy = sums[2];
    p.edge_pixels = count;
    const double n = static_cast<double>(m) * m;
    const double a = sxx / n, c = syy / n, b = sxy / n;
    p.min_eigen = 0.5 * ((a + c) - std::sqrt((a - c) * (a - c) + 4.0 * b * b));
    return p;
}

void select_patches(const ImageView& img, const SelectorParams& prm, int margin, PatchSet& out,
                    const FixedPatternMap* fixed) {
    out.count = 0;
    out.areas = 0;
    const int n = prm.area, m = prm.patch;
    const int usable_w = img.width - 2 * margin, usable_h = img.height - 2 * margin;
    if (usable_w < n || usable_h < n) return;
    const int cols = usable_w / n, rows = usable_h / n;
    // Centre the grid in the usable region.
    const int ox = margin + (usable_w - cols * n) / 2, oy = margin + (usable_h - rows * n) / 2;
    std::array<Patch, kMaxPatches> cand;
    int nc = 0;
    for (int r = 0; r < rows; ++r) {
        for (int c = 0; c < cols; ++c) {
            ++out.areas;
            const int x = ox + c * n + (n - m) / 2, y = oy + r * n + (n - m) / 2;
            if (fixed && fixed->excluded(x - 4, y - 4, x + m + 4, y + m + 4)) continue;
            const Patch p = score_patch(img, x, y, m, prm.sobel_threshold);
            if (p.edge_pixels <= prm.min_edge_pixels) continue;  // Eq. 5.16
            if (p.min_eigen < prm.min_eigen) continue;
            if (nc < kMaxPatches) cand[nc++] = p;
        }
    }
    // Best conditioned first; ties broken by position so the order is total.
    std::sort(cand.begin(), cand.begin() + nc, [](const Patch& a, const Patch& b) {
        if (a.min_eigen != b.min_eigen) return a.min_eigen > b.min_eigen;
        return a.y != b.y ? a.y < b.y : a.x < b.x;
    });
    out.count = std::min({nc, prm.max_patches, kMaxPatches});
    std::copy(cand.begin(), cand.begin() + out.count, out.patches.begin());
}

}  // namespace suelo::vo
