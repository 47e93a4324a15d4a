// Patch selection (thesis Sec. 5.2.2, Eqs. 5.1-5.16): the image is tiled in
// n x n search areas, each with an m x m patch at its centre. Horizontal and
// vertical Sobel responses of the patch are binarized at Delta and multiplied;
// the patch is a candidate when more than Theta pixels survive.
//
// suelo adds the structure tensor's smaller eigenvalue (Shi-Tomasi) of the
// same Sobel responses: a patch whose texture runs in one direction only (an
// edge, a stripe) counts many edge pixels but cannot be aligned along the
// edge, so it is also required to have min_eigen above a threshold. The grid
// keeps the selection spread over the image.
#pragma once

#include <array>
#include <cstdint>

#include "vo/fixed_pattern.h"
#include "vo/image.h"

namespace suelo::vo {

struct SelectorParams {
    int patch = 32;            // m (thesis Table 6.2)
    int area = 60;             // n (thesis Table 6.2)
    int sobel_threshold = 8;   // Delta (Eqs. 5.12-5.13)
    int min_edge_pixels = 16;  // Theta (Eq. 5.16)
    double min_eigen = 0.0;    // per pixel, in (Sobel units)^2; 0 = thesis rule only
    int max_patches = 64;
};

struct Patch {
    int x = 0, y = 0;        // top-left corner in the image
    int edge_pixels = 0;     // the thesis's count (Eq. 5.16)
    double min_eigen = 0.0;  // smaller structure-tensor eigenvalue per pixel
};

constexpr int kMaxPatches = 128;

struct PatchSet {
    std::array<Patch, kMaxPatches> patches;
    int count = 0;
    int areas = 0;  // search areas examined
};

// Scores one m x m patch with top-left (x, y); needs a 1-pixel border.
Patch score_patch(const ImageView& img, int x, int y, int m, int sobel_threshold);

// Selects patches over the whole image, best min_eigen first. A border of
// `margin` pixels is left free (the tracker searches around each patch).
// `fixed`: no patch where an image-fixed pattern sits (nullptr: anywhere).
void select_patches(const ImageView& img, const SelectorParams& p, int margin, PatchSet& out,
                    const FixedPatternMap* fixed = nullptr);

}  // namespace suelo::vo
