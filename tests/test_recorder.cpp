// The recorder on a disk that fills up: a FileWriter with a byte budget
// (partial writes, then ENOSPC, as a full file system does) in place of
// the real one. Whatever was recorded before the disk filled must replay.
#include <dirent.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "app/replay_runner.h"
#include "dataset/euroc_dataset.h"
#include "dataset/record_files.h"
#include "dataset/recorder.h"
#include "dataset/replay_devices.h"
#include "tests/support/cmocka.h"
#include "tests/support/dataset.h"
#include "tests/support/util.h"

using namespace suelo;
using test::contains;

namespace {

// The real file system with `free` bytes left: writes beyond it are cut
// short, then refused with ENOSPC; removing or truncating gives space back.
class SmallDisk final : public FileWriter {
  public:
    // `write_us`: each write takes that long (a slow card: the writer falls
    // behind the taps, with frames and IMU samples queued).
    explicit SmallDisk(size_t free, int write_us = 0) : free_(free), write_us_(write_us) {}
    int create(const char* path) override {
        const int fd = real_.create(path);
        if (fd >= 0) {
            free_ += sizes_[path];
            sizes_[path] = 0;
            paths_[fd] = path;
        }
        return fd;
    }
    ssize_t write(int fd, const void* buf, size_t len) override {
        if (write_us_ > 0) usleep(static_cast<useconds_t>(write_us_));
        if (free_ == 0) return -ENOSPC;
        const ssize_t n = real_.write(fd, buf, std::min(len, free_));
        if (n > 0) {
            free_ -= static_cast<size_t>(n);
            sizes_[paths_[fd]] += static_cast<size_t>(n);
        }
        return n;
    }
    int truncate(int fd, off_t len) override {
        size_t& size = sizes_[paths_[fd]];
        free_ += size - static_cast<size_t>(len);
        size = static_cast<size_t>(len);
        return real_.truncate(fd, len);
    }
    int sync(int fd) override { return real_.sync(fd); }
    int close(int fd) override {
        paths_.erase(fd);
        return real_.close(fd);
    }
    int remove(const char* path) override {
        free_ += sizes_[path];
        sizes_.erase(path);
        return real_.remove(path);
    }

  private:
    FileWriter& real_ = linux_file_writer();
    size_t free_;
    int write_us_;
    std::map<std::string, size_t> sizes_;
    std::map<int, std::string> paths_;
};

std::vector<std::string> list_dir(const std::string& path) {
    std::vector<std::string> names;
    if (DIR* d = opendir(path.c_str())) {
        while (dirent* e = readdir(d))
            if (e->d_name[0] != '.') names.push_back(e->d_name);
        closedir(d);
    }
    std::sort(names.begin(), names.end());
    return names;
}

// The frame files cam0/data.csv names, in order; every row must be whole.
std::vector<std::string> index_rows(const std::string& csv) {
    std::istringstream in(test::read_file(csv));
    std::vector<std::string> names;
    std::string line;
    while (std::getline(in, line)) {
        if (line.empty() || line[0] == '#') continue;
        const size_t comma = line.find(',');
        assert_true(comma != std::string::npos);
        const std::string name = line.substr(comma + 1);
        assert_string_equal(name.c_str(), (line.substr(0, comma) + ".jpg").c_str());
        names.push_back(name);
    }
    return names;
}

std::vector<std::string> sorted(std::vector<std::string> v) {
    std::sort(v.begin(), v.end());
    return v;
}

struct Source {
    test::TempDir dir;
    test::DriveSpec spec;
    test::WrittenDataset written;
    hal::EurocDataset ds;
    size_t frame_bytes(size_t k) const { return test::read_file(ds.frames[k].path).size(); }
};

void make_source(Source& src) {
    src.spec.duration_s = 0.6;
    src.written = test::write_dataset(src.dir.path(), src.spec);
    std::string error;
    assert_true(hal::load_euroc(src.dir.path(), src.ds, error));
}

// Records the source through the taps (frames and IMU samples in time
// order, lossless) onto `disk`. The recorder's close() result.
int record(const Source& src, const std::string& out, FileWriter& disk, Recorder*& rec_out,
           std::unique_ptr<Recorder>& rec) {
    RecorderParams rp;
    rp.dir = out;
    rp.width = src.spec.width;
    rp.height = src.spec.height;
    rp.fps = src.spec.fps;
    rp.camera = src.ds.camera;
    rp.lossless = true;
    rec = std::make_unique<Recorder>(rp, disk);
    rec_out = rec.get();
    std::string error;
    assert_int_equal(rec->open(error), 0);
    hal::ReplayClock clock(0);
    hal::ReplayCamera camera(src.ds, clock);
    hal::ReplayImu imu(src.ds, clock);
    hal::Camera& cam = rec->camera(camera);
    hal::ImuSource& taps_imu = rec->imu(imu);
    cam.start();
    for (const auto& f : src.ds.frames) {
        clock.sleep_until(f.t);
        hal::ImuSample s;
        while (taps_imu.poll(s) > 0) {
        }
        hal::Frame frame;
        assert_int_equal(cam.dequeue(frame, 0), 0);
        cam.requeue(frame);
    }
    return rec->close();
}

Config replay_config() {
    Config cfg;
    cfg.imu.calibration_samples = 20;
    cfg.scheduler.lock_memory = false;
    return cfg;
}

// The recording replays: every frame it lists is whole and decodes.
void check_replays(const std::string& out, size_t frames) {
    ReplayOptions o;
    o.dataset = out;
    o.trajectory = out + ".tum";
    o.quiet = true;
    ReplaySummary sum;
    assert_int_equal(run_replay(o, replay_config(), sum), 0);
    assert_int_equal(sum.frames_in_dataset, frames);
    assert_int_equal(sum.frames, frames);
    assert_int_equal(sum.skipped, 0);
    assert_int_equal(sum.bad_rows, 0);
}

}  // namespace

static void test_a_full_disk_stops_the_recording_and_keeps_what_was_written(void**) {
    Source src;
    make_source(src);
    const size_t n = src.ds.frames.size();
    // Room for the yaml, the headers, 20 frames and half of the 21st.
    size_t budget = 2000;
    for (size_t k = 0; k < 20; ++k)
        budget += src.frame_bytes(k);
    budget += src.frame_bytes(20) / 2;
    SmallDisk disk(budget, 3000);
    const std::string out = src.dir.file("rec");
    std::unique_ptr<Recorder> owner;
    Recorder* rec = nullptr;
    assert_int_equal(record(src, out, disk, rec, owner), -ENOSPC);
    const RecorderStats st = rec->stats();
    std::printf("# %s\n", rec->error().c_str());
    assert_true(st.stopped);
    assert_int_equal(st.write_errors, 1);
    const size_t kept = st.frames;
    assert_true(kept >= 15 && kept <= 20);
    assert_int_equal(kept + 1 + st.frames_discarded, n);  // the failed one, then nothing
    const std::string failed_name = std::to_string(src.ds.frames[kept].t) + ".jpg";
    assert_true(contains(rec->error(),
                         out + "/mav0/cam0/data/" + failed_name + ": No space left on device ("));
    assert_true(contains(rec->error(), "recording stopped; the " + std::to_string(kept) +
                                           " frames before it are kept"));
    // The index lists exactly the frames on disk, each whole; no empty or
    // partial files are left behind.
    const auto rows = index_rows(out + "/mav0/cam0/data.csv");
    assert_int_equal(rows.size(), kept);
    assert_true(list_dir(out + "/mav0/cam0/data") == sorted(rows));
    for (size_t k = 0; k < kept; ++k)
        assert_true(test::read_file(out + "/mav0/cam0/data/" + rows[k]) ==
                    test::read_file(src.ds.frames[k].path));
    // The IMU samples queued before the failure are kept: the IMU covers
    // every kept frame.
    hal::EurocDataset rec_ds;
    std::string error;
    assert_true(hal::load_euroc(out, rec_ds, error));
    assert_false(rec_ds.imu.empty());
    assert_true(rec_ds.imu.back().t >= rec_ds.frames.back().t);
    check_replays(out, kept);
}

static void test_a_disk_full_at_the_index_flush_drops_the_unlisted_frames(void**) {
    Source src;
    make_source(src);
    const size_t n = src.ds.frames.size();
    // Every frame fits, cam0/data.csv's rows do not: 100 bytes for them.
    size_t budget = 0;
    for (size_t k = 0; k < n; ++k)
        budget += src.frame_bytes(k);
    {
        test::TempDir probe;  // what open() writes: the yaml and the headers
        SmallDisk big(1 << 20);
        RecorderParams rp;
        rp.dir = probe.file("r");
        rp.width = src.spec.width;
        rp.height = src.spec.height;
        rp.fps = src.spec.fps;
        rp.camera = src.ds.camera;
        Recorder r(rp, big);
        std::string error;
        assert_int_equal(r.open(error), 0);
        r.close();
        for (const char* f : {"/mav0/cam0/sensor.yaml", "/mav0/cam0/data.csv",
                              "/mav0/imu0/data.csv", "/mav0/mag0/data.csv"})
            budget += test::read_file(rp.dir + f).size();
    }
    SmallDisk disk(budget + 100);
    const std::string out = src.dir.file("rec");
    std::unique_ptr<Recorder> owner;
    Recorder* rec = nullptr;
    assert_int_equal(record(src, out, disk, rec, owner), -ENOSPC);
    std::printf("# %s\n", rec->error().c_str());
    const size_t kept = rec->stats().frames;
    // Normally cam0/data.csv's flush at the end fails (a slow machine may
    // flush once a second before, and then a frame fails instead).
    assert_true(contains(rec->error(), ": No space left on device"));
    assert_true(kept >= 2 && kept < n);
    const auto rows = index_rows(out + "/mav0/cam0/data.csv");
    assert_int_equal(rows.size(), kept);
    assert_true(list_dir(out + "/mav0/cam0/data") == sorted(rows));
    check_replays(out, kept);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_a_full_disk_stops_the_recording_and_keeps_what_was_written),
        cmocka_unit_test(test_a_disk_full_at_the_index_flush_drops_the_unlisted_frames),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
