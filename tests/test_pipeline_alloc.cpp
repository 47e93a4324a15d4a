// The whole frame pipeline (IMU loop, frame loop with decode, VO and fusion,
// integrator tick, output) allocates nothing once it runs: every buffer and
// ring is made at start-up.
#include <atomic>
#include <cstdlib>
#include <new>

#include "firmware/pipeline.h"
#include "hal/linux/clock_linux.h"
#include "hal/replay/euroc_dataset.h"
#include "hal/replay/replay_devices.h"
#include "tests/support/cmocka.h"
#include "tests/support/dataset.h"
#include "tests/support/util.h"

// GCC cannot see that these replacements pair malloc with free on purpose.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
static std::atomic<long> g_allocations{0};
void* operator new(size_t n) {
    g_allocations.fetch_add(1, std::memory_order_relaxed);
    if (void* p = std::malloc(n ? n : 1)) return p;
    throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
    std::free(p);
}
void operator delete(void* p, size_t) noexcept {
    std::free(p);
}

using namespace suelo;

namespace {

struct CountingSink : PoseSink {
    void write(const fusion::PoseSample&) override { ++poses; }
    long poses = 0;
};

}  // namespace

static void test_pipeline_allocates_nothing_per_frame(void**) {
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
    const long before = g_allocations.load();
    const long poses_before = sink.poses;
    sched.run_until(900 * hal::kNsPerMs);
    const long allocated = g_allocations.load() - before;
    assert_true(sink.poses - poses_before >= 40);  // frames really went through
    assert_int_equal(allocated, 0);
    assert_int_equal(pipeline.stats().skipped, 0);
    // The counter does see allocations (so the zero above means something).
    const long c0 = g_allocations.load();
    void* probe = ::operator new(16);  // a call, which the compiler may not elide
    ::operator delete(probe);
    assert_int_equal(g_allocations.load() - c0, 1);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pipeline_allocates_nothing_per_frame),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
