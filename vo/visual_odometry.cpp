#include "vo/visual_odometry.h"

#include <cmath>
#include <cstring>

#include "vo/kernels.h"

namespace suelo::vo {

VisualOdometry::VisualOdometry(const VoParams& params, int width, int height)
    : params_(params),
      fixed_(params.fixed_pattern, width / 2, height / 2),
      frame_aligner_(params.frame, width / 2, height / 2),
      frame_model_(params.camera, width, height, params.frame.level) {
    params_.tracker.patch = params_.selector.patch;
    // Keep room for the full search around every patch.
    margin_ = 2 * params_.tracker.coarse_radius + 4;
    for (int i = 0; i < 3; ++i) {
        level0_[i].resize(width, height);
        level1_[i].resize(width / 2, height / 2);
    }
    const size_t m2 = static_cast<size_t>(params_.tracker.patch) * params_.tracker.patch;
    lk_gradients_.resize(2 * m2 * kMaxPatches);
    if (params_.aligner != Aligner::kDefault) align_scratch_ = std::make_unique<AlignScratch>();
}

Track VisualOdometry::track_one(const Pyramid& a, const Pyramid& b, const Patch& patch, double du,
                                double dv, const TrackerParams& tp, const LkTemplate* tmpl,
                                int light) {
    if (params_.aligner == Aligner::kDefault)
        return track_patch(a, b, patch, du, dv, tp, tmpl, light);
    return track_patch_aligned(params_.aligner, params_.align, *align_scratch_, a, b, patch, du, dv,
                               tp, light);
}

void VisualOdometry::predict_shift(const Patch& p, const Se2& m, double& du, double& dv) const {
    const CameraGeometry& c = params_.camera;
    const double half = (params_.selector.patch - 1) / 2.0;
    const double u = p.x + half, v = p.y + half;
    double X = 0, Y = 0, u2 = u, v2 = v;
    du = dv = 0;
    if (!pixel_to_floor(c, u, v, X, Y)) return;
    // Q = R(-yaw) (P - t)
    const double cs = std::cos(m.yaw), sn = std::sin(m.yaw);
    const double px = X - m.x, py = Y - m.y;
    if (!floor_to_pixel(c, cs * px + sn * py, -sn * px + cs * py, u2, v2)) return;
    du = u2 - u;
    dv = v2 - v;
}

FrameMotion VisualOdometry::track(int from, int to, const Se2& predicted, bool trusted) {
    TrackerParams narrow = params_.tracker;
    narrow.coarse_radius = params_.tracker.predicted_radius;
    const Pyramid a{level0_[from].view(), level1_[from].view()};
    const Pyramid b{level0_[to].view(), level1_[to].view()};
    const PatchSet& ps = sets_[from];
    const double gain = light_gain(from, to);
    for (int i = 0; i < ps.count; ++i) {
        double du = 0, dv = 0;
        if (params_.predict) predict_shift(ps.patches[i], predicted, du, dv);
        const LkTemplate* tmpl = lk_template_ok_[i] ? &lk_templates_[i] : nullptr;
        const int light = brightness_step(from, i, gain);
        if (trusted) {
            tracks_[i] = track_one(a, b, ps.patches[i], du, dv, narrow, tmpl, light);
            if (tracks_[i].status == TrackStatus::kOk && !tracks_[i].coarse_at_edge) continue;
        }
        tracks_[i] = track_one(a, b, ps.patches[i], du, dv, params_.tracker, tmpl, light);
    }
    if (params_.forward_backward) {
        for (int i = 0; i < ps.count; ++i) {
            if (tracks_[i].status != TrackStatus::kOk) continue;
            const int m = params_.selector.patch;
            const bool back =
                params_.backward_half
                    ? check_backward_half(a, b, ps.patches[i], m, tracks_[i])
                    : check_backward(a.level0, b.level0, ps.patches[i], m, tracks_[i]);
            if (!back) tracks_[i].status = TrackStatus::kInconsistent;
        }
    }
    FrameMotion m = estimate_motion(ps.patches.data(), tracks_.data(), ps.count,
                                    params_.selector.patch, params_.camera, params_.model);
    if (m.inliers < params_.min_inliers) m.valid = false;
    m.light_step = gain != 1.0;
    return m;
}

double VisualOdometry::light_gain(int from, int to) const {
    if (light_[from] == 0) return 1.0;
    // Below a few per cent the whole-frame ratio says more about the view
    // changing (bright newsprint entering the frame) than about the light,
    // and plain SAD with the mean-normalized Lucas-Kanade absorbs it: only
    // a real step (a light switched, exposure jumped) shifts the templates,
    // so that bright patches are not clipped at 255 for nothing.
    const double gain = static_cast<double>(light_[to]) / static_cast<double>(light_[from]);
    return std::fabs(gain - 1.0) < params_.min_light_step ? 1.0 : gain;
}

int VisualOdometry::brightness_step(int from, int i, double gain) const {
    if (gain == 1.0) return 0;
    const int m = params_.selector.patch;
    const Patch& p = sets_[from].patches[i];
    const double mean = lk_template_ok_[i] ? static_cast<double>(lk_templates_[i].sums[5]) / (m * m)
                                           : block_sum(level0_[from].view().row(p.y) + p.x,
                                                       level0_[from].width(), m, m) /
                                                 static_cast<double>(m * m);
    return static_cast<int>(std::lround(mean * (gain - 1.0)));
}

bool needs_keyframe(const VoParams& p, double shift_px, double yaw_rad, int inliers,
                    int key_inliers) {
    // Inliers are counted against the most the keyframe has tracked, not
    // against the patches it selected: on a weak floor a third of them may
    // never track, and re-keying every frame would chain frame to frame,
    // an alignment error added per frame instead of per keyframe.
    return shift_px > p.rekey_shift_px || std::fabs(yaw_rad) > p.rekey_yaw_deg * M_PI / 180.0 ||
           inliers < p.rekey_inlier_fraction * key_inliers;
}

void VisualOdometry::make_keyframe(int index) {
    select_patches(level0_[index].view(), params_.selector, margin_, sets_[index], &fixed_);
    const int m = params_.tracker.patch;
    const size_t m2 = static_cast<size_t>(m) * m;
    const PatchSet& ps = sets_[index];
    for (int i = 0; i < ps.count; ++i) {
        int16_t* gx = lk_gradients_.data() + 2 * m2 * i;
        lk_template_ok_[i] = make_lk_template(level0_[index].view(), ps.patches[i].x,
                                              ps.patches[i].y, m, gx, gx + m2, lk_templates_[i]);
    }
    key_ = index;
    key_to_prev_ = Se2{};
    key_inliers_ = 0;
    ++keyframes_;
}

int VisualOdometry::free_slot() const {
    int cur = 0;
    while (cur == key_ || cur == prev_)
        ++cur;
    return cur;
}

void VisualOdometry::take_frame(const ImageView& frame, int cur) {
    Image& l0 = level0_[cur];
    if (frame.data != l0.data() || frame.stride != l0.width())
        for (int y = 0; y < l0.height(); ++y)
            std::memcpy(l0.row(y), frame.row(y), l0.width());
    downsample2(l0.view(), level1_[cur].data(), level1_[cur].width());
    // The light (every 4th row) and, from a moving floor, the fixed pattern.
    const double moved_px =
        velocity_known_ ? std::hypot(velocity_.x, velocity_.y) / params_.camera.metres_per_pixel()
                        : 0.0;
    light_[cur] = fixed_.update(level1_[cur].view(), moved_px);
}

// The motion since the previous frame, predicted: the last velocity over
// this frame's interval (a gap after a camera stall scales it up, and the
// search is then not narrowed), the gyro's rotation when there is one.
VisualOdometry::Prediction VisualOdometry::predict(double dyaw_hint, double dt) const {
    Prediction p;
    if (!std::isnan(dt) && !std::isnan(velocity_dt_) && velocity_dt_ > 0)
        p.scale = dt / velocity_dt_;
    p.step = Se2{velocity_.x * p.scale, velocity_.y * p.scale, velocity_.yaw * p.scale};
    p.gyro = !std::isnan(dyaw_hint);
    if (p.gyro) p.step.yaw = dyaw_hint;
    p.trusted = velocity_known_ && p.scale < 2.5;
    return p;
}

// Tracks the frame against the keyframe, or, when the keyframe lost the
// view, against the previous frame made the keyframe. key_to_cur and the
// increment since the previous frame are set when m is valid.
FrameMotion VisualOdometry::measure(int cur, const Prediction& p, Se2& key_to_cur, Se2& increment) {
    FrameMotion m = track(key_, cur, compose(key_to_prev_, p.step), p.trusted);
    m = with_whole_frame(cur, compose(key_to_prev_, p.step), p.gyro, m);
    key_to_cur = Se2{m.dx, m.dy, m.dyaw};
    if (m.valid) {
        increment = compose(inverse(key_to_prev_), key_to_cur);
    } else if (prev_ != key_) {
        ++fallbacks_;
        make_keyframe(prev_);
        m = track(key_, cur, p.step, p.trusted);
        m = with_whole_frame(cur, p.step, p.gyro, m);
        key_to_cur = Se2{m.dx, m.dy, m.dyaw};
        increment = key_to_cur;
    }
    return m;
}

// Across a gap the wide search can lock onto the wrong period of a
// repetitive floor; the gyro's rotation over the gap is good to a few
// hundredths of a degree. A match that disagrees with it is refused and the
// motion model stands in (flagged), as for a lost track.
bool VisualOdometry::refused_across_gap(const Prediction& p, double dyaw_hint,
                                        const Se2& increment) const {
    if (p.trusted || !velocity_known_ || !p.gyro) return false;
    return std::fabs(increment.yaw - dyaw_hint) >
           params_.gap_yaw_tolerance_rad +
               params_.gap_yaw_tolerance_fraction * std::fabs(dyaw_hint);
}

FrameMotion VisualOdometry::process(const ImageView& frame, double dyaw_hint, double dt) {
    const int cur = free_slot();
    take_frame(frame, cur);
    if (!have_key_) {
        make_keyframe(cur);
        prev_ = cur;
        have_key_ = true;
        velocity_ = Se2{};
        velocity_known_ = false;
        return FrameMotion{};
    }
    const Prediction p = predict(dyaw_hint, dt);
    Se2 key_to_cur, increment;
    FrameMotion m = measure(cur, p, key_to_cur, increment);
    m.keyframe = keyframes_;  // measured from it, valid or not (before any new one)
    if (m.valid && refused_across_gap(p, dyaw_hint, increment)) {
        ++gap_rejects_;
        m.valid = false;
    }
    if (!m.valid) return lost(cur, m, p.step, dt);
    m.after_gap = p.scale >= 2.5;
    m.gap_supported =
        m.after_gap && 2 * m.inliers >= std::max(key_inliers_, 2 * params_.min_inliers);
    m.dx = increment.x;
    m.dy = increment.y;
    m.dyaw = increment.yaw;
    m.key_yaw = key_to_cur.yaw;
    accept(cur, m, key_to_cur, dt);
    return m;
}

// A measured frame: the velocity and the keyframe's bookkeeping follow it.
void VisualOdometry::accept(int cur, const FrameMotion& m, const Se2& key_to_cur, double dt) {
    velocity_ = Se2{m.dx, m.dy, m.dyaw};
    velocity_dt_ = dt;
    velocity_known_ = true;
    predicted_s_ = 0.0;
    key_to_prev_ = key_to_cur;
    prev_ = cur;
    const double shift_px =
        std::hypot(key_to_cur.x, key_to_cur.y) / params_.camera.metres_per_pixel();
    key_inliers_ = std::max(key_inliers_, m.inliers);
    // Held by the whole frame alone, the keyframe stays until it has moved
    // or turned too far: re-keying for the patches' absence would chain the
    // estimate frame to frame.
    const int inliers = m.whole_frame_alone ? key_inliers_ : m.inliers;
    if (needs_keyframe(params_, shift_px, key_to_cur.yaw, inliers, key_inliers_))
        make_keyframe(cur);
}

Estimate3 VisualOdometry::prediction_estimate(const Se2& predicted, bool gyro) const {
    const FrameAlignParams& fp = params_.frame;
    Estimate3 e;
    e.x[0] = predicted.x;
    e.x[1] = predicted.y;
    e.x[2] = predicted.yaw;
    const double st = fp.prior_px * params_.camera.metres_per_pixel();
    const double sy = (gyro ? fp.prior_yaw_gyro_deg : fp.prior_yaw_deg) * M_PI / 180.0;
    e.info[0][0] = e.info[1][1] = 1.0 / (st * st);
    e.info[2][2] = 1.0 / (sy * sy);
    return e;
}

FrameMotion VisualOdometry::with_whole_frame(int cur, const Se2& predicted, bool gyro,
                                             const FrameMotion& m) {
    const FrameAlignParams& fp = params_.frame;
    if (fp.mode == FrameAlignMode::kOff) return m;
    const bool weak = !m.valid || m.inliers < fp.min_inliers;
    if (fp.mode == FrameAlignMode::kWeak && !weak) return m;
    if (frame_reference_ != keyframes_) {
        frame_aligner_.set_reference(level1_[key_].view(), &fixed_);
        frame_reference_ = keyframes_;
    }
    const Se2 seed = m.valid ? Se2{m.dx, m.dy, m.dyaw} : predicted;
    const FrameAlignResult r =
        frame_aligner_.align(level1_[cur].view(), frame_model_.warp_for(seed));
    Se2 motion;
    double jac[3][3];
    if (!r.ok || !frame_model_.motion_for(r.warp, seed, motion, jac)) return m;
    Estimate3 whole;
    whole.x[0] = motion.x;
    whole.x[1] = motion.y;
    whole.x[2] = motion.yaw;
    pull_back_information(r.info, jac, whole.info);
    Estimate3 other = prediction_estimate(predicted, gyro);
    if (m.valid) {
        other.x[0] = m.dx;
        other.x[1] = m.dy;
        other.x[2] = m.dyaw;
        std::memcpy(other.info, m.info, sizeof other.info);
    }
    Estimate3 fused;
    if (!fuse_estimates(other, whole, fused)) return m;
    FrameMotion out = m;
    out.dx = fused.x[0];
    out.dy = fused.x[1];
    out.dyaw = fused.x[2];
    std::memcpy(out.info, fused.info, sizeof out.info);
    out.whole_frame = true;
    out.whole_frame_alone = !m.valid;
    out.valid = true;
    ++whole_frame_;
    if (!m.valid) ++whole_frame_alone_;
    return out;
}

FrameMotion VisualOdometry::lost(int cur, const FrameMotion& m, const Se2& step, double dt) {
    // Start again from this frame. Until then the motion model stands in
    // (flagged), for at most max_predict_s in a row: a stall or a blurred
    // frame loses no distance, a robot that stopped on a blank floor does
    // not drive on for ever.
    FrameMotion out = m;
    out.dx = out.dy = out.dyaw = 0.0;
    // Without the frame's time (dt NaN) there is no telling how long the
    // prediction would cover: nothing stands in, as before.
    if (velocity_known_ && !std::isnan(dt) && predicted_s_ + dt <= params_.max_predict_s) {
        out.dx = step.x;
        out.dy = step.y;
        out.dyaw = step.yaw;
        out.predicted = true;
        predicted_s_ += dt;
        ++predicted_;
        // The velocity stays, per second, for the next frame's prediction.
        velocity_ = Se2{step.x, step.y, step.yaw};
        velocity_dt_ = dt;
    } else {
        velocity_ = Se2{};
        velocity_known_ = false;
    }
    make_keyframe(cur);
    prev_ = cur;
    return out;
}

}  // namespace suelo::vo
