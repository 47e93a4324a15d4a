// `suelo optimizers`: the aligners of vo/aligners.h compared on a dataset's
// floor (the reference's fifth program, its Sec. 4.5.1, for the optimizers
// its method leaves open). From each sampled frame, the frame shifted by a
// known sub-pixel amount (bilinear, plus seeded noise) is the "next" frame;
// the patches selection picks are aligned into it from starts 0..15 px off
// the truth, by every method on both costs, and once more into the same
// frame with a brightness step. Prints a table, writes two SVG charts.
#pragma once

#include <cstdint>
#include <string>

#include "firmware/config/config.h"

namespace suelo {

struct OptimizersOptions {
    std::string dataset;
    std::string out = ".";  // directory for the SVG charts
    int frames = 12;        // frames sampled, spread over the dataset
    int patches = 12;       // per frame, spread over the selected ones
    uint32_t seed = 1;
};

// The sampling: the start offsets (px from the truth), what counts as a
// success, the synthetic frame's noise and brightness step.
constexpr int kOffsets[] = {0, 1, 2, 3, 5, 7, 10, 15};
constexpr int kOffsetCount = sizeof kOffsets / sizeof kOffsets[0];
constexpr double kSuccessPx = 0.5;
constexpr double kNoiseGrey = 2.0;
constexpr int kBrightnessStep = 25;

// 0 on success, 1 on bad input or no usable patch (printed).
int run_optimizers(const OptimizersOptions& opt, const Config& cfg);

}  // namespace suelo
