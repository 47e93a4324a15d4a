// Brightness steps between keyframe and frame (a light step, auto-exposure,
// LED flicker): the zero-mean search's kernels (block sums, the shifted
// template) against their scalar references and a naive formula, and
// patches on a low-contrast floor still tracked across a step of +/-20
// grey levels (and the whole odometry across a light step), where plain SAD
// matched nothing.
#include <cmath>
#include <random>
#include <vector>

#include "tests/support/cmocka.h"
#include "tests/support/render.h"
#include "vo/kernels.h"
#include "vo/motion_estimator.h"
#include "vo/patch_selector.h"
#include "vo/patch_tracker.h"
#include "vo/visual_odometry.h"

using namespace suelo;
using namespace suelo::vo;

static void test_block_sum_matches_scalar_and_formula(void**) {
    std::mt19937 rng(3);
    const int stride = 300;
    std::vector<uint8_t> img(stride * 260);
    for (auto& p : img)
        p = static_cast<uint8_t>(rng());
    img[0] = 255;
    for (int w : {1, 7, 16, 31, 64, 100, 256})
        for (int h : {1, 5, 16, 64, 256}) {
            uint32_t naive = 0;
            for (int y = 0; y < h; ++y)
                for (int x = 0; x < w; ++x)
                    naive += img[y * stride + x];
            assert_int_equal(block_sum_scalar(img.data(), stride, w, h), naive);
            assert_int_equal(block_sum(img.data(), stride, w, h), naive);
        }
    // The largest block, all white: 255 * 256 * 256 without overflow.
    std::vector<uint8_t> white(256 * 256, 255);
    assert_int_equal(block_sum(white.data(), 256, 256, 256), 255u * 256u * 256u);
}

static void test_add_offset_matches_scalar_and_saturates(void**) {
    std::mt19937 rng(4);
    const int stride = 80, w = 37, h = 9;  // a tail after two 16-pixel blocks
    std::vector<uint8_t> src(stride * h);
    for (auto& p : src)
        p = static_cast<uint8_t>(rng());
    src[0] = 0;
    src[1] = 255;
    for (int off : {-300, -255, -20, -1, 0, 1, 20, 255, 300}) {
        std::vector<uint8_t> a(w * h, 7), b(w * h, 9);
        add_offset(src.data(), stride, w, h, off, a.data());
        add_offset_scalar(src.data(), stride, w, h, off, b.data());
        assert_memory_equal(a.data(), b.data(), a.size());
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const int want = std::min(255, std::max(0, src[y * stride + x] + off));
                assert_int_equal(a[y * w + x], want);
            }
    }
}

namespace {

constexpr int kW = 320, kH = 240;

CameraGeometry camera() {
    return test::pinhole(kW, kH, 400.0, 0.04);
}

// A low-contrast floor: 25 % of the texture's contrast around mid-grey,
// then `offset` grey levels brighter.
void render_dim(const test::FloorTexture& tex, const test::Pose2& pose, double offset, Image& l0,
                Image& l1) {
    test::render_view(tex, pose, camera(), l0);
    for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x) {
            uint8_t& p = l0.row(y)[x];
            p = static_cast<uint8_t>(std::lround(128.0 + 0.25 * (p - 128.0) + offset));
        }
    downsample2(l0.view(), l1.data(), l1.width());
}

}  // namespace

static void test_tracks_survive_a_brightness_step_on_low_contrast(void**) {
    const test::FloorTexture tex(21);
    const double mpp = camera().height_m / camera().fx;
    const test::Pose2 moved{2.6 * mpp, -1.3 * mpp, 0.0};
    for (double step : {20.0, -20.0}) {
        Image a0(kW, kH), a1(kW / 2, kH / 2), b0(kW, kH), b1(kW / 2, kH / 2);
        render_dim(tex, test::Pose2{}, 0.0, a0, a1);
        render_dim(tex, moved, step, b0, b1);
        SelectorParams sp;
        sp.patch = 32;
        sp.area = 60;
        sp.sobel_threshold = 2;
        sp.min_edge_pixels = 8;
        PatchSet ps;
        select_patches(a0.view(), sp, 16, ps);
        assert_true(ps.count >= 8);
        const Pyramid pa{a0.view(), a1.view()}, pb{b0.view(), b1.view()};
        Track tracks[kMaxPatches];
        int ok = 0;
        for (int i = 0; i < ps.count; ++i) {
            tracks[i] = track_patch(pa, pb, ps.patches[i], 0, 0, TrackerParams{}, nullptr,
                                    static_cast<int>(step));
            if (tracks[i].status != TrackStatus::kOk) continue;
            ++ok;
        }
        assert_true(ok >= ps.count * 3 / 4);
        const FrameMotion fm =
            estimate_motion(ps.patches.data(), tracks, ps.count, 32, camera(), MotionModel::kSe2);
        assert_true(fm.valid);
        assert_true(std::fabs(fm.dx - moved.x) < 0.05 * mpp);
        assert_true(std::fabs(fm.dy - moved.y) < 0.05 * mpp);
    }
}

static void test_odometry_measures_the_light_step_itself(void**) {
    // Two low-contrast frames, the second 1.35x brighter (a light switched
    // on): VisualOdometry finds the step from the frames and tracks across.
    const test::FloorTexture tex(23);
    const double mpp = camera().height_m / camera().fx;
    const test::Pose2 moved{-1.8 * mpp, 2.2 * mpp, 0.0};
    VoParams p;
    p.camera = camera();
    p.selector.patch = 32;
    p.selector.area = 60;
    p.selector.sobel_threshold = 2;
    p.selector.min_edge_pixels = 8;
    p.forward_backward = true;
    VisualOdometry vo(p, kW, kH);
    Image a0(kW, kH), a1(kW / 2, kH / 2), b0(kW, kH), b1(kW / 2, kH / 2);
    render_dim(tex, test::Pose2{}, 0.0, a0, a1);
    render_dim(tex, moved, 0.0, b0, b1);
    for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x)
            b0.row(y)[x] = static_cast<uint8_t>(std::min(255L, std::lround(1.35 * b0.row(y)[x])));
    assert_false(vo.process(a0.view(), NAN, 1.0 / 90).valid);
    const FrameMotion fm = vo.process(b0.view(), NAN, 1.0 / 90);
    assert_true(fm.valid);
    assert_true(fm.inliers >= 8);
    // Robot motion is the camera's: forward = image up, left = image left.
    const double moved_px = std::hypot(fm.dx, fm.dy) / mpp;
    assert_true(std::fabs(moved_px - std::hypot(moved.x, moved.y) / mpp) < 0.05);
    int brighter = 0;
    for (int i = 0; i < vo.patches().count; ++i)
        if (vo.tracks()[i].status == TrackStatus::kOk && vo.tracks()[i].brightness > 30) ++brighter;
    assert_true(brighter >= 8);  // 0.35 x the patches' means of about 128
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_block_sum_matches_scalar_and_formula),
        cmocka_unit_test(test_add_offset_matches_scalar_and_saturates),
        cmocka_unit_test(test_tracks_survive_a_brightness_step_on_low_contrast),
        cmocka_unit_test(test_odometry_measures_the_light_step_itself),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
