// `suelo error-surface`: the photometric error (SSD, thesis Eq. 5.17) of one
// patch of frame K-1 over its whole search area in frame K, drawn as a heat
// map and a 3-D surface, with the optimum the aligner finds marked - the
// reference's optimization tool (its Figs. 6.4, 6.5), for tuning the
// selection thresholds on real floors.
#pragma once

#include <string>

#include "firmware/config/config.h"

namespace suelo {

struct ErrorSurfaceOptions {
    std::string dataset;
    int frame = 1;                 // K >= 1
    bool have_patch = false;       // else: the best-conditioned selected patch
    int patch_x = 0, patch_y = 0;  // top-left corner in frame K-1
    std::string out = "error-surface.svg";
    bool paths = false;  // draw every aligner's path (vo/aligners.h) from no shift
};

// 0 on success, 1 on bad input (printed).
int run_error_surface(const ErrorSurfaceOptions& opt, const Config& cfg);

}  // namespace suelo
