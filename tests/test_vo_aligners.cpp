// The aligners of vo/aligners.h on a patch whose true shift is known
// exactly: frames sampled from an analytic texture (a sum of sinusoids, so
// the shifted frame is the texture sampled at shifted points, not an
// interpolation of the first).
#include <cmath>
#include <cstdio>

#include "tests/support/cmocka.h"
#include "vo/aligners.h"
#include "vo/kernels.h"

using namespace suelo;
using namespace suelo::vo;

namespace {

constexpr int kSize = 128, kPatch = 24, kAt = 52;

struct Frame {
    Image l0{kSize, kSize};
    Image l1{kSize / 2, kSize / 2};
    Pyramid pyr() const { return Pyramid{l0.view(), l1.view()}; }
};

// Six waves of 7 to 30 px, and optionally a ramp of `ramp` grey levels a
// pixel across x (a floor lit from one side).
double texture(double x, double y, double ramp) {
    static const double kWave[6][4] = {
        {0.031, 0.017, 0.3, 22}, {-0.021, 0.043, 1.7, 20}, {0.067, -0.029, 2.9, 16},
        {0.012, 0.088, 4.1, 14}, {0.101, 0.054, 5.3, 12},  {-0.083, 0.122, 0.9, 10},
    };
    double v = 128 + ramp * (x - kAt - kPatch / 2);
    for (const auto& w : kWave)
        v += w[3] * std::sin(2 * M_PI * (w[0] * x + w[1] * y) + w[2]);
    return v;
}

// The texture seen shifted by (tx, ty): f(u - t), plus `light` grey levels.
void render(Frame& f, double tx, double ty, double light = 0, double ramp = 0) {
    for (int y = 0; y < kSize; ++y)
        for (int x = 0; x < kSize; ++x) {
            const double v = texture(x - tx, y - ty, ramp) + light;
            f.l0.row(y)[x] = static_cast<uint8_t>(std::lround(std::fmin(255, std::fmax(0, v))));
        }
    downsample2(f.l0.view(), f.l1.data(), f.l1.width());
}

AlignProblem problem(const Frame& a, const Frame& b, double sx = 0, double sy = 0) {
    return AlignProblem{a.pyr(), b.pyr(), kAt, kAt, kPatch, sx, sy, 0};
}

const Aligner kAll[] = {
    Aligner::kDefault,      Aligner::kExhaustive,           Aligner::kGradientDescent,
    Aligner::kGaussNewton,  Aligner::kInverseCompositional, Aligner::kLevenbergMarquardt,
    Aligner::kParticleSwarm};

// What each must reach: the fixed-point default works in 1/256 px on
// 8-bit samples, the parabola of the exhaustive search is biased between
// pixels, the rest iterate on the floating-point cost.
double tolerance(Aligner a) {
    return a == Aligner::kExhaustive ? 0.12 : a == Aligner::kDefault ? 0.06 : 0.03;
}

AlignScratch scratch;  // 48 KB: not on the test's stack

}  // namespace

static void test_every_method_recovers_a_subpixel_shift(void**) {
    Frame a, b;
    render(a, 0, 0);
    render(b, 1.37, -0.62);
    for (AlignCost cost : {AlignCost::kZeroMean, AlignCost::kSsd})
        for (Aligner m : kAll) {
            AlignParams p;
            p.cost = cost;
            const AlignResult r = align_patch(m, problem(a, b), p, scratch);
            const double err = std::hypot(r.dx - 1.37, r.dy + 0.62);
            std::printf("# %-22s %-9s %.3f,%.3f error %.4f px, %d iterations, %d evaluations\n",
                        aligner_name(m), align_cost_name(cost), r.dx, r.dy, err, r.iterations,
                        r.evaluations);
            assert_true(r.converged());
            assert_true(err < tolerance(m));
            assert_true(r.evaluations > 0);
            assert_true(r.cost < 2.0);  // rounding of 8-bit frames only
        }
}

static void test_the_swarm_is_deterministic_for_a_seed(void**) {
    Frame a, b;
    render(a, 0, 0);
    render(b, -2.3, 3.6);
    AlignParams p;
    p.seed = 7;
    const AlignResult r1 = align_patch(Aligner::kParticleSwarm, problem(a, b), p, scratch);
    const AlignResult r2 = align_patch(Aligner::kParticleSwarm, problem(a, b), p, scratch);
    assert_true(r1.dx == r2.dx && r1.dy == r2.dy && r1.cost == r2.cost);
    assert_int_equal(r1.evaluations, r2.evaluations);
    assert_int_equal(r1.iterations, r2.iterations);
    // Another seed flies another way to the same place.
    p.seed = 8;
    const AlignResult r3 = align_patch(Aligner::kParticleSwarm, problem(a, b), p, scratch);
    assert_true(r3.dx != r1.dx);
    assert_true(std::hypot(r1.dx + 2.3, r1.dy - 3.6) < 0.03);
    assert_true(std::hypot(r3.dx + 2.3, r3.dy - 3.6) < 0.03);
}

// A floor lit from one side (a ramp of 6 grey levels a pixel) seen 40
// levels brighter: SSD pays the step less where the ramp is darker, and
// settles there; the zero-mean cost does not see the step at all.
static void test_a_brightness_step_needs_the_zero_mean_cost(void**) {
    Frame a, b;
    render(a, 0, 0, 0, 6.0);
    render(b, 0.8, 0.4, 40, 6.0);
    for (Aligner m : {Aligner::kExhaustive, Aligner::kGaussNewton, Aligner::kInverseCompositional,
                      Aligner::kLevenbergMarquardt}) {
        AlignParams p;
        const AlignResult zm = align_patch(m, problem(a, b), p, scratch);
        p.cost = AlignCost::kSsd;
        const AlignResult ssd = align_patch(m, problem(a, b), p, scratch);
        const double ezm = std::hypot(zm.dx - 0.8, zm.dy - 0.4);
        const double essd = std::hypot(ssd.dx - 0.8, ssd.dy - 0.4);
        std::printf("# %-22s zero-mean error %.3f px, ssd %.3f px\n", aligner_name(m), ezm, essd);
        assert_true(ezm < tolerance(m));
        assert_true(essd > 1.0);
    }
}

static void test_a_flat_patch_is_degenerate(void**) {
    Frame a, b;
    for (int y = 0; y < kSize; ++y)
        for (int x = 0; x < kSize; ++x)
            a.l0.row(y)[x] = b.l0.row(y)[x] = 90;
    downsample2(a.l0.view(), a.l1.data(), a.l1.width());
    downsample2(b.l0.view(), b.l1.data(), b.l1.width());
    for (Aligner m : {Aligner::kLevenbergMarquardt, Aligner::kGaussNewton,
                      Aligner::kInverseCompositional, Aligner::kGradientDescent}) {
        const AlignResult r = align_patch(m, problem(a, b, 1.0, -2.0), AlignParams{}, scratch);
        assert_int_equal(r.status, AlignStatus::kDegenerate);
        assert_true(r.dx == 1.0 && r.dy == -2.0);  // left where it started
        assert_true(r.cost == 0.0);
    }
}

static void test_leaving_the_image_is_reported(void**) {
    Frame a, b;
    render(a, 0, 0);
    render(b, 0, 0);
    AlignProblem prob = problem(a, b, -70, 0);  // the whole window lies left of the image
    for (Aligner m : kAll) {
        const AlignResult r = align_patch(m, prob, AlignParams{}, scratch);
        assert_int_equal(r.status, AlignStatus::kOutOfBounds);
    }
    prob = problem(a, b);
    prob.x = 0;  // no border for the template's gradients
    assert_int_equal(align_patch(Aligner::kGaussNewton, prob, AlignParams{}, scratch).status,
                     AlignStatus::kOutOfBounds);
}

static void test_paths_and_names(void**) {
    Frame a, b;
    render(a, 0, 0);
    render(b, 1.5, 0.5);
    AlignPath path;
    const AlignResult r =
        align_patch(Aligner::kGaussNewton, problem(a, b), AlignParams{}, scratch, &path);
    assert_int_equal(path.count, r.iterations + 1);
    assert_true(path.x[0] == 0.0 && path.y[0] == 0.0);
    assert_true(path.x[path.count - 1] == r.dx && path.y[path.count - 1] == r.dy);
    for (Aligner m : kAll) {
        Aligner back = Aligner::kDefault;
        assert_true(parse_aligner(aligner_name(m), back));
        assert_int_equal(back, m);
    }
    Aligner x;
    assert_false(parse_aligner("newton", x));
    AlignCost c;
    assert_true(parse_align_cost("ssd", c) && c == AlignCost::kSsd);
    assert_false(parse_align_cost("sad", c));
}

// In the tracker: its integer search, then the aligner.
static void test_track_patch_aligned(void**) {
    Frame a, b;
    render(a, 0, 0);
    render(b, 4.3, -3.2);
    const Patch patch{kAt, kAt, 0, 0.0};
    TrackerParams tp;
    tp.patch = kPatch;
    const Track def = track_patch(a.pyr(), b.pyr(), patch, 0, 0, tp);
    for (Aligner m : kAll) {
        if (m == Aligner::kDefault) continue;
        const Track t =
            track_patch_aligned(m, AlignParams{}, scratch, a.pyr(), b.pyr(), patch, 0, 0, tp);
        assert_int_equal(t.status, TrackStatus::kOk);
        assert_true(std::hypot(t.dx - 4.3, t.dy + 3.2) < tolerance(m));
        assert_int_equal(t.best_sad, def.best_sad);  // the same integer search
        assert_true(t.residual < 1.5);
    }
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_every_method_recovers_a_subpixel_shift),
        cmocka_unit_test(test_the_swarm_is_deterministic_for_a_seed),
        cmocka_unit_test(test_a_brightness_step_needs_the_zero_mean_cost),
        cmocka_unit_test(test_a_flat_patch_is_degenerate),
        cmocka_unit_test(test_leaving_the_image_is_reported),
        cmocka_unit_test(test_paths_and_names),
        cmocka_unit_test(test_track_patch_aligned),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
