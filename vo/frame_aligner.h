// The second motion estimate, from the whole frame instead of patches: the
// keyframe's image on a coarse pyramid level (80 x 60 of 640 x 480 at
// level 3), masked (the vignetted border, the fixed-pattern cells), aligned
// to the current frame's for an image-plane rotation and translation by
// inverse-compositional Gauss-Newton on zero-mean, unit-variance
// intensities with Huber weights (ECC-like: blind to a change of exposure
// or contrast). It needs no texture that patches can hold on to: faint
// marble veins and the glow of a reflection move with the floor as a whole.
// Its Gauss-Newton Hessian over the residual variance is its information
// matrix: on a tile joint or stripes it is rank-deficient (the shift along
// them is not seen), which the fusion with the patch or gyro estimate
// (vo/estimate_fusion.h) fills in. FrameMotionModel carries image warps to
// robot motion and back through the camera model, as the patches' centres
// are. Allocated at construction; set_reference() and align() allocate
// nothing.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "base/camera_model.h"
#include "base/se2.h"
#include "vo/fixed_pattern.h"
#include "vo/image.h"

namespace suelo::vo {

enum class FrameAlignMode {
    kOff,
    kWeak,    // only where the patch estimate is weak or lost (the robot's budget)
    kAlways,  // every frame, fused with the patch estimate by information
};

struct FrameAlignParams {
    FrameAlignMode mode = FrameAlignMode::kOff;
    int level = 3;       // pyramid level (0 = full resolution): 3 = 80 x 60 of 640 x 480
    int iterations = 8;  // Gauss-Newton steps at most
    int border_px = 32;  // full-resolution pixels masked along each edge (vignetting, blur)
    // Both images less their local mean over (2 r + 1)^2 level pixels: a
    // lamp's reflection, what the vignetting correction leaves and the
    // light's slope stay put in the image and, smooth, would pull the
    // alignment towards zero (a 40-grey-level reflection: 13 % short with
    // r = 4). At level 3, r = 2 (a 40 px box at full resolution) was the
    // best of 1, 2, 4, 8 on the marble renders.
    int high_pass_px = 2;
    // The alignment may move the seed's warp by at most this (full
    // resolution px, a rotation counted at the frame's corner); beyond, it
    // is refused. 3 px at level 3.
    double max_correction_px = 24.0;
    double huber = 1.5;      // residuals beyond this many sigmas are weighted down (Huber)
    double min_valid = 0.5;  // share of the unmasked pixels that must land inside the frame
    // weak mode: a patch estimate with fewer inliers gets the whole frame's
    // too (the low-texture flag's 12).
    int min_inliers = 12;
    // Without a patch estimate the prediction (motion model, gyro yaw) is
    // the other estimate: its translation sigma (full-resolution px) and
    // its yaw sigma with and without the gyro.
    double prior_px = 3.0;
    double prior_yaw_gyro_deg = 0.05;
    double prior_yaw_deg = 1.0;
    // The pixels' residuals are not independent (blur, JPEG, the texture's
    // own correlation): the information is divided by this.
    double info_deflation = 4.0;
    // Directions with less than this share of the largest information (the
    // rotation counted at the frame's corner) are dropped: along a joint,
    // JPEG and the pixel grid leave a trace that is not the floor's.
    // The Gauss-Newton steps leave them out too (a pseudo-inverse): along
    // what the frame does not see the warp stays at the seed.
    double min_direction_ratio = 1e-3;
};

// An image-plane rigid motion at the aligner's level, about the level's
// centre c: q' = R(theta) (q - c) + c + t. A reference pixel q is seen at q'.
struct ImageWarp {
    double tx = 0, ty = 0, theta = 0;  // level px, level px, rad
};

struct FrameAlignResult {
    bool ok = false;
    ImageWarp warp;
    double info[3][3] = {};  // of (tx, ty, theta), per level px^2 and rad^2
    double rms = 0;          // residual, in the template's standard deviations
    int used = 0;            // pixels in the last step
    int iterations = 0;
};

class FrameAligner {
  public:
    // level1_width x level1_height: the half-resolution image it is given.
    FrameAligner(const FrameAlignParams& p, int level1_width, int level1_height);

    // The reference (the keyframe's half-resolution image); `fixed` (may be
    // null) masks its flagged cells once it is ready.
    void set_reference(const ImageView& level1, const FixedPatternMap* fixed);
    // The current frame's half-resolution image aligned to the reference,
    // starting from `seed`.
    FrameAlignResult align(const ImageView& level1, const ImageWarp& seed);

    int width() const { return w_; }
    int height() const { return h_; }
    int reference_pixels() const { return n_; }

  private:
    void build_level(const ImageView& level1, std::vector<float>& out);
    void high_pass(const uint8_t* in, std::vector<float>& out);
    bool masked(int x, int y, const FixedPatternMap* fixed) const;
    // One Gauss-Newton step from w; false when too few pixels land inside.
    bool step(const ImageWarp& w, double sigma, double h[3][3], double g[3], double& rr,
              double& wsum);
    bool sample_current(const ImageWarp& w, double& mean, double& inv_std);

    FrameAlignParams p_;
    int w_ = 0, h_ = 0, n_ = 0;
    double cx_ = 0, cy_ = 0;
    std::vector<uint8_t> level_, scratch_;  // the level, and the ones on the way to it
    std::vector<float> ref_, cur_;          // the reference and the current frame, high-passed
    std::vector<float> prefix_, box_;       // the high pass's running sums
    // Per unmasked reference pixel: position about c, template value
    // (zero mean, unit variance) and its Jacobian row (gx, gy, gtheta).
    std::vector<float> qx_, qy_, t_, jx_, jy_, jt_;
    std::vector<float> s_;  // the current frame sampled at the warped pixel (NaN: outside)
};

// Robot motion <-> image warp at an aligner's level, through the camera
// model (intrinsics, distortion, mounting): a 4 x 4 grid of image points is
// put on the floor once, and a motion's warp is the rigid fit of where the
// grid's floor points are seen after it (as VisualOdometry predicts patch
// shifts).
class FrameMotionModel {
  public:
    FrameMotionModel(const CameraGeometry& cam, int width, int height, int level);
    ImageWarp warp_for(const Se2& motion) const;
    // The motion whose warp is w (Newton from seed); jac = d warp / d motion
    // there, rows (tx, ty, theta), columns (dx, dy, dyaw). False when the
    // grid left the floor.
    bool motion_for(const ImageWarp& w, const Se2& seed, Se2& motion, double jac[3][3]) const;
    // d warp / d motion at m, by central differences.
    void jacobian(const Se2& m, double jac[3][3]) const;

  private:
    static constexpr int kGrid = 16;
    CameraGeometry cam_;
    double scale_ = 1, offset_ = 0;  // level px = (full px - offset) / scale
    double cx_ = 0, cy_ = 0;         // the level's centre
    int n_ = 0;
    std::array<double, kGrid> fx_{}, fy_{}, ux_{}, uy_{};  // floor points; their level px
};

}  // namespace suelo::vo
