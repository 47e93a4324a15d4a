// The whole frame pipeline (IMU loop, frame loop with decode, VO and fusion,
// integrator tick, output) allocates nothing once it runs: every buffer and
// ring is made at start-up.
#include <cstdlib>

#include "dataset/euroc_dataset.h"
#include "dataset/replay_devices.h"
#include "firmware/pipeline/pipeline.h"
#include "hal/linux/clock_linux.h"
#include "tests/support/alloc_counter.h"
#include "tests/support/cmocka.h"
#include "tests/support/dataset.h"
#include "tests/support/util.h"

using namespace suelo;

namespace {

struct CountingSink : PoseSink {
    void write(const fusion::PoseSample&) override { ++poses; }
    long poses = 0;
};

}  // namespace

// Runs 0.5 s of frames after start-up with the given aligner.
static void check_no_allocation(vo::Aligner aligner) {
    test::TempDir dir;
    test::DriveSpec d;
    d.duration_s = 0.9;
    test::write_dataset(dir.path(), d);
    hal::EurocDataset ds;
    std::string error;
    assert_true(hal::load_euroc(dir.path(), ds, error));
    PipelineParams p;
    p.width = ds.width;
    p.height = ds.height;
    p.vo.camera = ds.camera;
    p.vo.selector.min_eigen = 50.0;
    p.vo.aligner = aligner;
    p.calibration_samples = 20;
    hal::LinuxClock wall;
    hal::ReplayClock clock(0);
    hal::ReplayCamera camera(ds, clock);
    hal::ReplayImu imu(ds, clock);
    CountingSink sink;
    Pipeline pipeline(p, clock, wall, camera, &imu, sink);
    Scheduler sched(clock);
    pipeline.add_loops(sched);
    camera.start();
    sched.run_until(400 * hal::kNsPerMs);  // calibration and the first frames
    const long before = test::allocations();
    const long poses_before = sink.poses;
    sched.run_until(900 * hal::kNsPerMs);
    const long allocated = test::allocations() - before;
    assert_true(sink.poses - poses_before >= 40);  // frames really went through
    assert_int_equal(allocated, 0);
    assert_int_equal(pipeline.stats().skipped, 0);
    assert_true(test::allocation_counter_works());  // so a zero means something
}

static void test_pipeline_allocates_nothing_per_frame(void**) {
    check_no_allocation(vo::Aligner::kDefault);
}

// The alternative aligners (vo.aligner) work in the scratch VO made at
// start-up and on the stack. The swarm shares their cost and is left out
// for its time (hundreds of evaluations a patch).
static void test_other_aligners_allocate_nothing(void**) {
    for (vo::Aligner a :
         {vo::Aligner::kExhaustive, vo::Aligner::kGradientDescent, vo::Aligner::kGaussNewton,
          vo::Aligner::kInverseCompositional, vo::Aligner::kLevenbergMarquardt})
        check_no_allocation(a);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pipeline_allocates_nothing_per_frame),
        cmocka_unit_test(test_other_aligners_allocate_nothing),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
