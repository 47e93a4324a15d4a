// Keyframe visual odometry. Patches are selected on a keyframe and tracked
// into every new frame (with a prediction from the motion so far), so the
// per-frame alignment errors do not add up frame after frame: the error
// grows per keyframe, not per frame. A new keyframe is taken when the view
// has moved or turned too far for translation-only patch alignment, or when
// too few patches still track; if the keyframe loses the frame altogether,
// the previous frame takes over as keyframe and the increment is measured
// from it. Each call returns the motion since the previous frame.
// Everything is allocated in the constructor; process() allocates nothing.
#pragma once

#include <array>
#include <cmath>
#include <memory>
#include <vector>

#include "base/camera_model.h"
#include "base/se2.h"
#include "vo/aligners.h"
#include "vo/estimate_fusion.h"
#include "vo/frame_aligner.h"
#include "vo/image.h"
#include "vo/motion_estimator.h"
#include "vo/patch_selector.h"
#include "vo/patch_tracker.h"

namespace suelo::vo {

struct VoParams {
    SelectorParams selector;
    TrackerParams tracker;
    // The sub-pixel step: kDefault is the tracker's own fixed-point
    // inverse-compositional refinement; any other refines the tracker's
    // integer match with that aligner on align.cost (vo/aligners.h).
    Aligner aligner = Aligner::kDefault;
    AlignParams align;
    CameraGeometry camera;
    MotionModel model = MotionModel::kSe2;
    bool predict = true;                 // predict each patch's shift from the motion so far
    double rekey_shift_px = 10.0;        // new keyframe past this image shift...
    double rekey_yaw_deg = 3.0;          // ...or this rotation from the keyframe
    double rekey_inlier_fraction = 0.6;  // of the keyframe's best inlier count
    int min_inliers = 6;
    bool forward_backward = true;  // check_backward() on every track
    // A gap in the frames (a USB camera stalls for 0.15-0.3 s) is bridged by
    // the motion model: the last velocity over the gap predicts the shift,
    // searched wide; when even that fails, the prediction stands in, for at
    // most this long in a row.
    double max_predict_s = 0.5;
    // After a gap, a measured rotation further than this from the gyro's
    // (dyaw_hint) is refused: radians plus a fraction of the gyro's rotation.
    double gap_yaw_tolerance_rad = 0.5 * M_PI / 180.0;
    double gap_yaw_tolerance_fraction = 0.05;
    bool backward_half = true;  // ...on the half-resolution level (check_backward_half)
    // The templates follow a light step between keyframe and frame larger
    // than this fraction (the ratio of the frames' mean grey levels).
    double min_light_step = 0.05;
    FixedPatternParams fixed_pattern;  // no patches on what stays put in the image
    FrameAlignParams frame;            // the whole-frame estimate (vo/frame_aligner.h)
};

// Whether a frame just measured against the keyframe becomes the next
// keyframe: it moved (shift_px) or turned (yaw_rad) too far from it, or
// it kept fewer than rekey_inlier_fraction of the most inliers
// (key_inliers) a frame has had against this keyframe.
bool needs_keyframe(const VoParams& p, double shift_px, double yaw_rad, int inliers,
                    int key_inliers);

using suelo::Se2;  // base/se2.h

class VisualOdometry {
  public:
    VisualOdometry(const VoParams& params, int width, int height);

    // Feeds one grey frame (same size as constructed). Returns the motion
    // since the previous frame (invalid for the first frame).
    // dyaw_hint: yaw change since the previous frame from the gyro, radians,
    // or NaN when there is none; it replaces the rotation in the prediction.
    // dt: seconds since the previous frame (NaN: one frame period, as
    // before), which scales the velocity to the gap.
    FrameMotion process(const ImageView& frame, double dyaw_hint, double dt = NAN);

    // Where the next frame goes (width x height, stride = width): a decoder
    // that writes straight into it and passes its view to process() spares
    // the copy. Valid until the next process().
    uint8_t* next_frame_buffer() { return level0_[free_slot()].data(); }

    const PatchSet& patches() const { return sets_[key_]; }
    const std::array<Track, kMaxPatches>& tracks() const { return tracks_; }
    uint64_t keyframes() const { return keyframes_; }
    uint64_t fallbacks() const { return fallbacks_; }
    uint64_t predicted() const { return predicted_; }      // frames given the prediction
    uint64_t gap_rejects() const { return gap_rejects_; }  // post-gap matches the gyro refuted
    uint64_t whole_frame() const {
        return whole_frame_;
    }  // frames the whole frame's estimate joined
    uint64_t whole_frame_alone() const {
        return whole_frame_alone_;
    }  // ...stood in for the patches
    const FixedPatternMap& fixed_pattern() const { return fixed_; }
    void reset() { have_key_ = false; }

  private:
    // process()'s prediction of the motion since the previous frame.
    struct Prediction {
        Se2 step;              // the motion
        double scale = 1.0;    // this frame's interval over the last measured one
        bool trusted = false;  // from measured motion, no gap: the small search first
        bool gyro = false;     // step.yaw is the gyro's
    };
    int free_slot() const;  // the buffer that is neither keyframe nor previous frame
    // The frame into slot cur: its half-resolution level, light, fixed pattern.
    void take_frame(const ImageView& frame, int cur);
    Prediction predict(double dyaw_hint, double dt) const;
    FrameMotion measure(int cur, const Prediction& p, Se2& key_to_cur, Se2& increment);
    bool refused_across_gap(const Prediction& p, double dyaw_hint, const Se2& increment) const;
    void accept(int cur, const FrameMotion& m, const Se2& key_to_cur, double dt);
    void predict_shift(const Patch& p, const Se2& m, double& du, double& dv) const;
    // trusted: the prediction comes from measured motion, so the small
    // search window is tried first.
    FrameMotion track(int from, int to, const Se2& predicted, bool trusted);
    Track track_one(const Pyramid& a, const Pyramid& b, const Patch& patch, double du, double dv,
                    const TrackerParams& tp, const LkTemplate* tmpl, int light);
    void make_keyframe(int index);
    // The light step from frame `from` to `to` (their light ratio), 1 when
    // it is too small to be one.
    double light_gain(int from, int to) const;
    // Grey levels patch i of the keyframe `from` is brighter by under that gain.
    int brightness_step(int from, int i, double gain) const;
    FrameMotion lost(int cur, const FrameMotion& m, const Se2& step, double dt);
    // The whole frame's estimate of keyframe -> cur fused into the patches'
    // m (or, where they have none, into the prediction `predicted`, its yaw
    // the gyro's when `gyro`); m itself when it is off, not needed or fails.
    FrameMotion with_whole_frame(int cur, const Se2& predicted, bool gyro, const FrameMotion& m);
    // What the prediction is worth as the whole frame's partner.
    Estimate3 prediction_estimate(const Se2& predicted, bool gyro) const;

    VoParams params_;
    int margin_;
    std::array<Image, 3> level0_;
    std::array<Image, 3> level1_;
    // The light of each frame: the sum of every 4th row of its level1_. Between the
    // keyframe and a frame, their ratio is the light step (room light,
    // exposure, flicker: all multiply the flat-field corrected picture).
    std::array<uint64_t, 3> light_{};
    FixedPatternMap fixed_;
    std::array<PatchSet, 3> sets_;
    // The keyframe's Lucas-Kanade templates (one per patch of sets_[key_]),
    // made with the keyframe; their gradients live in lk_gradients_.
    std::array<LkTemplate, kMaxPatches> lk_templates_;
    std::array<bool, kMaxPatches> lk_template_ok_{};
    std::vector<int16_t> lk_gradients_;
    std::unique_ptr<AlignScratch> align_scratch_;  // made when params.aligner is not kDefault
    FrameAligner frame_aligner_;
    FrameMotionModel frame_model_;
    uint64_t frame_reference_ = ~0ull;  // the keyframe (its count) frame_aligner_ holds
    uint64_t whole_frame_ = 0, whole_frame_alone_ = 0;
    std::array<Track, kMaxPatches> tracks_;
    int key_ = 0, prev_ = 0;
    int key_inliers_ = 0;  // the most inliers a frame has had against the keyframe
    bool have_key_ = false;
    Se2 key_to_prev_;           // robot motion from the keyframe to the previous frame
    Se2 velocity_;              // last per-frame increment...
    double velocity_dt_ = NAN;  // ...over this many seconds (NaN: unknown)
    bool velocity_known_ = false;
    double predicted_s_ = 0.0;  // time covered by predictions in a row
    uint64_t predicted_ = 0;
    uint64_t keyframes_ = 0;
    uint64_t fallbacks_ = 0;
    uint64_t gap_rejects_ = 0;
};

}  // namespace suelo::vo
