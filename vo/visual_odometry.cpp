#include "vo/visual_odometry.h"

#include <cmath>
#include <cstring>

#include "vo/kernels.h"

namespace suelo::vo {

VisualOdometry::VisualOdometry(const VoParams& params, int width, int height) : params_(params) {
    params_.tracker.patch = params_.selector.patch;
    // Keep room for the full search around every patch.
    margin_ = 2 * params_.tracker.coarse_radius + 4;
    for (int i = 0; i < 2; ++i) {
        level0_[i].resize(width, height);
        level1_[i].resize(width / 2, height / 2);
    }
}

void VisualOdometry::predict_shift(const Patch& p, const FrameMotion& m, double& du,
                                   double& dv) const {
    const CameraGeometry& c = params_.camera;
    const double half = (params_.selector.patch - 1) / 2.0;
    const double u = p.x + half, v = p.y + half;
    double X = 0, Y = 0, u2 = u, v2 = v;
    du = dv = 0;
    if (!pixel_to_floor(c, u, v, X, Y)) return;
    // Q = R(-dyaw) (P - t)
    const double cs = std::cos(m.dyaw), sn = std::sin(m.dyaw);
    const double px = X - m.dx, py = Y - m.dy;
    if (!floor_to_pixel(c, cs * px + sn * py, -sn * px + cs * py, u2, v2)) return;
    du = u2 - u;
    dv = v2 - v;
}

FrameMotion VisualOdometry::process(const ImageView& frame, double dyaw_hint) {
    const int nxt = cur_ ^ 1;
    Image& l0 = level0_[nxt];
    for (int y = 0; y < l0.height(); ++y)
        std::memcpy(l0.row(y), frame.row(y), l0.width());
    downsample2(l0.view(), level1_[nxt].data(), level1_[nxt].width());

    FrameMotion motion;
    if (have_prev_) {
        const Pyramid prev{level0_[cur_].view(), level1_[cur_].view()};
        const Pyramid cur{level0_[nxt].view(), level1_[nxt].view()};
        FrameMotion pred = last_.valid ? last_ : FrameMotion{};
        if (!std::isnan(dyaw_hint)) pred.dyaw = dyaw_hint;
        const PatchSet& ps = sets_[cur_];
        for (int i = 0; i < ps.count; ++i) {
            double du = 0, dv = 0;
            if (params_.predict) predict_shift(ps.patches[i], pred, du, dv);
            tracks_[i] = track_patch(prev, cur, ps.patches[i], du, dv, params_.tracker);
        }
        motion = estimate_motion(ps.patches.data(), tracks_.data(), ps.count,
                                 params_.selector.patch, params_.camera, params_.model);
        last_ = motion;
    }
    select_patches(level0_[nxt].view(), params_.selector, margin_, sets_[nxt]);
    cur_ = nxt;
    have_prev_ = true;
    return motion;
}

}  // namespace suelo::vo
