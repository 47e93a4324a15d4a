// The fixed-pattern map (vo/fixed_pattern.h): what stays put in the image
// while the floor moves is flagged, a floor stripe along the direction of
// travel is not, the flags grow over a reflection's flanks and are in use
// before the average is full, and the selector puts no patch on a flagged cell.
#include <cmath>
#include <vector>

#include "tests/support/cmocka.h"
#include "tests/support/render.h"
#include "vo/fixed_pattern.h"
#include "vo/kernels.h"
#include "vo/patch_selector.h"

using namespace suelo;
using namespace suelo::vo;

namespace {

constexpr int kW = 320, kH = 240;  // level 1 of a 640 x 480 camera

CameraGeometry camera() {
    return test::pinhole(kW, kH, 200.0, 0.04);  // 0.2 mm per pixel
}

// Frame k of a floor driven forward 2 px a frame (image up), with a bright
// reflection at level-1 pixel (240, 60) and a stripe along the columns
// 64..79 that moves with the floor (constant down its column).
void frame(const test::FloorTexture& tex, int k, Image& img) {
    test::render_view(tex, test::Pose2{k * 4e-4, 0.0, 0.0}, camera(), img);
    for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x) {
            const double d2 = (x - 240.0) * (x - 240.0) + (y - 60.0) * (y - 60.0);
            double g = img.row(y)[x] + 70.0 * std::exp(-d2 / (2 * 12.0 * 12.0));
            if (x >= 64 && x < 80) g *= 0.5;
            img.row(y)[x] = static_cast<uint8_t>(std::lround(std::fmin(255.0, g)));
        }
}

// Cells flagged further than `reach` cells from the reflection's (15, 3).
int flagged_beyond(const FixedPatternMap& map, int reach) {
    int far = 0;
    for (int r = 0; r < map.rows(); ++r)
        for (int c = 0; c < map.cols(); ++c)
            far += map.flag(c, r) && (std::abs(c - 15) > reach || std::abs(r - 3) > reach);
    return far;
}

}  // namespace

static void test_reflection_flagged_stripe_not_and_no_patch_there(void**) {
    FixedPatternParams p;
    p.frames = 128;
    p.grow = 0;
    FixedPatternMap map(p, kW, kH);
    const test::FloorTexture tex(5, 0.0005);
    Image img(kW, kH);
    for (int k = 0; k < 260; ++k) {
        frame(tex, k, img);
        // The light sum is the frame's every 4th row, whatever the map does.
        const uint64_t light = map.update(img.view(), k < 40 ? 0.0 : 2.0);
        assert_int_equal(light, block_sum(img.data(), 4 * kW, kW, kH / 4));
        assert_true(map.ready() == (k >= 40 + 127));  // a still floor teaches nothing
    }
    assert_true(map.ready());
    assert_int_equal(map.cols(), 20);
    assert_int_equal(map.rows(), 15);
    // The reflection's cells (240, 60) / 16 = column 15, row 3...
    assert_true(map.flag(15, 3));
    assert_true(map.flag(14, 3) || map.flag(15, 4));
    // ...and nothing else: not the stripe (cell column 4), not the floor.
    assert_int_equal(flagged_beyond(map, 2), 0);
    assert_true(map.flagged() >= 2 && map.flagged() <= 12);
    // Full-resolution rectangles: the reflection's, and one far from it.
    assert_true(map.excluded(470, 110, 500, 140));
    assert_false(map.excluded(100, 300, 140, 340));

    // The selector puts no patch on a flagged cell of the full-resolution
    // frame of the same floor.
    CameraGeometry c0 = camera();
    c0.fx = c0.fy = 400.0;
    c0.cx = 319.5;
    c0.cy = 239.5;
    Image full(640, 480);
    test::render_view(tex, test::Pose2{}, c0, full);
    SelectorParams sp;
    sp.patch = 24;
    sp.area = 52;
    sp.min_eigen = 10.0;
    sp.max_patches = kMaxPatches;
    PatchSet with, without;
    select_patches(full.view(), sp, 16, without);
    select_patches(full.view(), sp, 16, with, &map);
    assert_true(without.count > with.count);
    for (int i = 0; i < with.count; ++i) {
        const Patch& q = with.patches[i];
        assert_false(map.excluded(q.x - 4, q.y - 4, q.x + 28, q.y + 28));
    }
    bool dropped_one = false;
    for (int i = 0; i < without.count; ++i) {
        const Patch& q = without.patches[i];
        dropped_one |= map.excluded(q.x - 4, q.y - 4, q.x + 28, q.y + 28);
    }
    assert_true(dropped_one);
}

// A reflection pulls a patch through its gradient, which reaches past the
// cells whose level stands out: grow = 1 flags their neighbours too (a
// reflection's flanks), and still nothing far from it.
static void test_the_flags_grow_over_the_reflections_flanks(void**) {
    FixedPatternParams p;
    p.frames = 128;
    p.grow = 0;
    FixedPatternParams g = p;
    g.grow = 1;
    FixedPatternMap core(p, kW, kH), grown(g, kW, kH);
    const test::FloorTexture tex(5, 0.0005);
    Image img(kW, kH);
    for (int k = 0; k < 200; ++k) {
        frame(tex, k, img);
        core.update(img.view(), 2.0);
        grown.update(img.view(), 2.0);
    }
    assert_true(core.ready() && grown.ready());
    int neighbours_only = 0;
    for (int r = 0; r < core.rows(); ++r)
        for (int c = 0; c < core.cols(); ++c) {
            if (core.flag(c, r)) assert_true(grown.flag(c, r));  // grown keeps the core
            bool next_to_core = false;
            for (int dr = -1; dr <= 1; ++dr)
                for (int dc = -1; dc <= 1; ++dc) {
                    const int rr = r + dr, cc = c + dc;
                    next_to_core |= rr >= 0 && rr < core.rows() && cc >= 0 && cc < core.cols() &&
                                    core.flag(cc, rr);
                }
            assert_true(grown.flag(c, r) == next_to_core);  // exactly one cell deeper
            neighbours_only += grown.flag(c, r) && !core.flag(c, r);
        }
    assert_true(neighbours_only >= 4);
    assert_int_equal(grown.flagged(), core.flagged() + neighbours_only);
    assert_int_equal(flagged_beyond(grown, 3), 0);
}

// The flags are in use from an eighth of the span of motion on (the
// threshold raised by sqrt(8) then), long before the average is full: the
// reflection is flagged by the first refresh, the stripe and the floor not.
static void test_a_reflection_is_flagged_before_the_span_is_full(void**) {
    FixedPatternParams p;
    p.frames = 128;  // active from 16 frames of motion, flags refreshed every 32
    p.grow = 0;
    FixedPatternMap map(p, kW, kH);
    const test::FloorTexture tex(5, 0.0005);
    Image img(kW, kH);
    for (int k = 0; k < 100; ++k) {
        frame(tex, k, img);
        map.update(img.view(), 2.0);
        assert_true(map.active() == (k >= 15));
        assert_false(map.ready());
        if (k < 31) assert_int_equal(map.flagged(), 0);  // no refresh yet
    }
    assert_true(map.flag(15, 3));
    assert_int_equal(flagged_beyond(map, 2), 0);
    assert_true(map.excluded(470, 110, 500, 140));
    assert_false(map.excluded(100, 300, 140, 340));
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_reflection_flagged_stripe_not_and_no_patch_there),
        cmocka_unit_test(test_the_flags_grow_over_the_reflections_flanks),
        cmocka_unit_test(test_a_reflection_is_flagged_before_the_span_is_full),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
