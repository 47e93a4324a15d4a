// What the recorder sustains on this machine's disk: MJPEG frames of the
// size the OV7251 sends (about 40 KB at 640x480) offered at 90 fps with a
// 100 Hz IMU for a few seconds, then as fast as the tap can go; prints the
// frames written, dropped, and the writer's throughput. Numbers only.
//   bench_record [seconds] [dir]
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include "dataset/recorder.h"

using namespace suelo;

namespace {

class FakeMjpegCamera final : public hal::Camera {
  public:
    explicit FakeMjpegCamera(size_t bytes) : data_(bytes, 0x55) {
        data_[0] = 0xff;
        data_[1] = 0xd8;
    }
    int start() override { return 0; }
    int stop() override { return 0; }
    int dequeue(hal::Frame& f, hal::TimeNs) override {
        f.data = data_.data();
        f.bytes = data_.size();
        f.format = hal::PixelFormat::kMjpeg;
        f.timestamp = t_ += 11111111;
        return 0;
    }
    int requeue(const hal::Frame&) override { return 0; }

  private:
    std::vector<uint8_t> data_;
    hal::TimeNs t_ = 0;
};

class FakeImu final : public hal::ImuSource {
  public:
    int poll(hal::ImuSample& s) override {
        s.t = t_ += 10000000;
        s.gyro[2] = 0.01;
        s.accel[2] = 9.81;
        return 1;
    }

  private:
    hal::TimeNs t_ = 0;
};

// Offers frames every `period_us` (with the IMU in between) for `seconds`.
double run(const std::string& dir, double seconds, int period_us, RecorderStats& out) {
    RecorderParams p;
    p.dir = dir;
    Recorder rec(p);
    FakeMjpegCamera cam(40000);
    FakeImu imu;
    hal::Camera& tap = rec.camera(cam);
    hal::ImuSource& imu_tap = rec.imu(imu);
    std::string error;
    if (rec.open(error) < 0) {
        std::fprintf(stderr, "bench_record: %s\n", error.c_str());
        std::exit(1);
    }
    const auto t0 = std::chrono::steady_clock::now();
    const auto end = t0 + std::chrono::milliseconds(static_cast<int>(seconds * 1000));
    hal::Frame f;
    hal::ImuSample s;
    for (int k = 0; std::chrono::steady_clock::now() < end; ++k) {
        tap.dequeue(f, 0);
        if (k % 9 < 8) imu_tap.poll(s);  // ~100 Hz against 90 fps
        std::this_thread::sleep_until(t0 + std::chrono::microseconds(period_us * (k + 1)));
    }
    rec.close();
    out = rec.stats();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int main(int argc, char** argv) {
    const double seconds = argc > 1 ? std::atof(argv[1]) : 3.0;
    const std::string base = argc > 2 ? argv[2] : "/tmp";
    char tmpl[512];
    std::snprintf(tmpl, sizeof tmpl, "%s/suelo-bench-record-XXXXXX", base.c_str());
    if (!mkdtemp(tmpl)) {
        std::perror("bench_record: mkdtemp");
        return 1;
    }
    std::printf("bench_record: 40 KB MJPEG frames + 100 Hz IMU into %s\n", tmpl);
    RecorderStats a, b;
    const double ta = run(std::string(tmpl) + "/paced", seconds, 11111, a);
    std::printf(
        "  at 90 fps for %.1f s:   %llu frames written, %llu dropped, %llu IMU rows, "
        "%llu fsyncs\n",
        ta, static_cast<unsigned long long>(a.frames),
        static_cast<unsigned long long>(a.frames_dropped), static_cast<unsigned long long>(a.imu),
        static_cast<unsigned long long>(a.fsyncs));
    const double tb = run(std::string(tmpl) + "/flood", seconds, 1000, b);
    std::printf(
        "  offered at 1000 fps, %.1f s: %llu frames written (%.0f frames/s, %.1f MB/s), "
        "%llu dropped at the tap\n",
        tb, static_cast<unsigned long long>(b.frames), b.frames / tb, b.bytes / tb / 1e6,
        static_cast<unsigned long long>(b.frames_dropped));
    const std::string rm = std::string("rm -rf ") + tmpl;
    return std::system(rm.c_str()) == 0 ? 0 : 1;
}
