// `suelo mosaic`: the frames of a recording stitched by their poses into one
// picture of the floor (mosaic/floor_mosaic.h), exposure and vignetting
// compensated, with the trajectory drawn on it: suelo's own (the replay's,
// run as `suelo replay` runs it) or a given TUM file's, and the dataset's
// ground truth when it has one. An RGB PNG whose "suelo-mosaic" text chunk
// says where it lies on the floor (for `suelo station --mosaic`).
#pragma once

#include <cstddef>
#include <cstdio>
#include <string>

#include "firmware/config/config.h"

namespace suelo {

struct MosaicOptions {
    std::string dataset;
    std::string out;         // the PNG
    std::string trajectory;  // TUM to stitch by; "": suelo replay's estimate
    double mm_per_px = 0;    // 0: the camera's ground resolution, coarser if too large
    int step = 1;            // every step-th frame
    bool quiet = false;      // no progress lines
};

// The largest mosaic made: a side, and pixels in all (11 bytes each at the
// peak: the blend's sum and weight, the RGB image).
constexpr int kMosaicMaxSide = 8000;
constexpr double kMosaicMaxPixels = 24e6;
// The largest floor a mosaic covers (m, each way): at 8000 px a side that
// is already 12.5 cm a pixel; beyond it a pose is a wild one, not a floor.
constexpr double kMosaicMaxExtentM = 1000.0;

struct MosaicSummary {
    std::string poses_from;  // "suelo replay" or the TUM file
    size_t frames_in_dataset = 0, frames_used = 0;
    size_t no_pose = 0;     // frames the trajectory does not cover (left out)
    size_t unreadable = 0;  // frame files missing or not decodable (left out)
    int width = 0, height = 0;
    double mm_per_px = 0;
    double residual = 0;        // mean |frame - mosaic| over the overlaps, grey levels
    double worst_residual = 0;  // the worst frame's
    size_t worst_frame = 0;     // its index in the dataset
    double gain_min = 1, gain_max = 1;
    double gradient = 0;  // the mosaic's mean |gradient|, grey levels per pixel
    bool groundtruth_drawn = false;
    double memory_mb = 0;
    double wall_s = 0;
};

// 0, or 1 with the reason on stderr.
int run_mosaic(const MosaicOptions& opt, const Config& cfg, MosaicSummary& summary);
void print_mosaic_summary(const MosaicSummary& s, FILE* out);

}  // namespace suelo
