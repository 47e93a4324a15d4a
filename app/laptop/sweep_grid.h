// The grid of `suelo sweep`: configuration keys and the values each takes,
// crossed into cells, each a whole configuration (the thesis's Tables
// 6.2-6.6: patch size x search area x threshold, nine tests a circuit).
// Any key of the table in firmware/config/config.cpp can be swept.
#pragma once

#include <string>
#include <vector>

#include "firmware/config/config.h"

namespace suelo {

// One --set: the keys it sets together and, per step, one value per key.
//   "vo.min_edge_pixels=8,16,24"                       one key, three steps
//   "vo.patch_size:vo.search_area=32:60,40:60,64:80"   two keys tied, three steps
struct SweepAxis {
    std::vector<std::string> keys;                // "section.name"
    std::vector<std::vector<std::string>> steps;  // [step][key]
};

// Parses one --set argument into `out`. Returns "" or what is wrong with it
// (an unknown key, a value the key refuses, a step with too few values).
std::string parse_sweep_axis(const std::string& arg, SweepAxis& out);

// "" or why the axes cannot be crossed (one key set by two of them).
std::string check_sweep_axes(const std::vector<SweepAxis>& axes);

// The grid without --set: the thesis's patch/area pairs (32/60, 40/60,
// 64/80) and suelo's own (24/52), each with the thesis's three thresholds
// Theta (8, 16, 24; vo.min_edge_pixels).
std::vector<SweepAxis> default_sweep_axes();

struct SweepCell {
    std::vector<std::string> values;  // one per key, in the order of sweep_keys()
    Config cfg;                       // the base with the values set
    std::string skipped;              // why the configuration refuses it ("": it runs)
};

// Every key of the axes, in their order: the columns of the tables.
std::vector<std::string> sweep_keys(const std::vector<SweepAxis>& axes);

// The cross product of the axes over `base`, the first axis varying
// fastest (as the thesis numbers its tests). A cell whose configuration
// validate_config() refuses is kept, with the reason in `skipped`.
std::vector<SweepCell> sweep_cells(const Config& base, const std::vector<SweepAxis>& axes);

// Which step of axes[axis] cell number `cell` of sweep_cells() has.
size_t axis_step(const std::vector<SweepAxis>& axes, size_t axis, size_t cell);

// "vo.patch_size=32 vo.search_area=60" for progress lines.
std::string describe_cell(const std::vector<std::string>& keys, const SweepCell& cell);

}  // namespace suelo
