// Frame-to-frame visual odometry: keeps the previous frame's pyramid and
// patches, tracks them into each new frame with a constant-velocity
// prediction, and returns the robot's motion between the two frames.
// Everything is allocated in the constructor; process() allocates nothing.
#pragma once

#include <array>

#include "vo/image.h"
#include "vo/motion_estimator.h"
#include "vo/patch_selector.h"
#include "vo/patch_tracker.h"

namespace suelo::vo {

struct VoParams {
    SelectorParams selector;
    TrackerParams tracker;
    CameraGeometry camera;
    MotionModel model = MotionModel::kSe2;
    bool predict = true;  // constant-velocity prediction of each patch's shift
};

class VisualOdometry {
  public:
    VisualOdometry(const VoParams& params, int width, int height);

    // Feeds one grey frame (same size as constructed). Returns the motion
    // since the previous frame (invalid for the first frame).
    // dyaw_hint: yaw change since the previous frame from the gyro, radians,
    // or NaN when there is none; it replaces the rotation in the prediction.
    FrameMotion process(const ImageView& frame, double dyaw_hint);

    const PatchSet& patches() const { return sets_[cur_]; }
    const std::array<Track, kMaxPatches>& tracks() const { return tracks_; }
    void reset() { have_prev_ = false; }

  private:
    void predict_shift(const Patch& p, const FrameMotion& m, double& du, double& dv) const;

    VoParams params_;
    int margin_;
    std::array<Image, 2> level0_;
    std::array<Image, 2> level1_;
    std::array<PatchSet, 2> sets_;
    std::array<Track, kMaxPatches> tracks_;
    int cur_ = 0;
    bool have_prev_ = false;
    FrameMotion last_;
};

}  // namespace suelo::vo
