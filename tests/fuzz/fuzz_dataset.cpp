// The dataset loader (hal/replay/euroc_dataset.h): sensor.yaml and the CSV
// index files of a recording. The input is the files one after another,
// each ended by a line "%%": mav0/cam0/sensor.yaml, mav0/cam0/data.csv,
// mav0/imu0/data.csv, mav0/mag0/data.csv,
// mav0/state_groundtruth_estimate0/data.csv; files the input does not reach
// are absent. They are written to a private directory in /dev/shm (load_euroc
// reads a directory) and loaded.
// Checks: a loaded dataset is what the header promises: a camera in range,
// at least two frames, every series strictly increasing in time, every value
// finite (accelerometer "nan" rows marked invalid), every skipped row listed.
#include <ftw.h>
#include <unistd.h>

#include <sys/stat.h>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "dataset/euroc_dataset.h"
#include "tests/fuzz/fuzz_support.h"

using namespace suelo;

namespace {

const char* const kFiles[] = {
    "mav0/cam0/sensor.yaml",
    "mav0/cam0/data.csv",
    "mav0/imu0/data.csv",
    "mav0/mag0/data.csv",
    "mav0/state_groundtruth_estimate0/data.csv",
};

std::string g_root;

void remove_root() {
    nftw(
        g_root.c_str(),
        [](const char* path, const struct stat*, int, struct FTW*) { return ::remove(path); }, 8,
        FTW_DEPTH | FTW_PHYS);
}

bool increasing(const std::vector<hal::TimeNs>& t) {
    for (size_t i = 1; i < t.size(); ++i)
        if (t[i] <= t[i - 1]) return false;
    return true;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
    char tmpl[] = "/dev/shm/suelo-fuzz-dataset-XXXXXX";
    char tmpl_tmp[] = "/tmp/suelo-fuzz-dataset-XXXXXX";
    const char* dir = mkdtemp(tmpl);
    if (!dir) dir = mkdtemp(tmpl_tmp);
    FUZZ_CHECK(dir != nullptr);
    g_root = dir;
    std::atexit(remove_root);
    for (const char* d :
         {"/mav0", "/mav0/cam0", "/mav0/imu0", "/mav0/mag0", "/mav0/state_groundtruth_estimate0"})
        FUZZ_CHECK(mkdir((g_root + d).c_str(), 0700) == 0);
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    // A huge resolution (tests/fuzz/found/dataset/huge-resolution) used to be
    // cast to int; the loader now refuses anything outside 64..4096 first.
    size_t pos = 0;
    for (const char* name : kFiles) {
        const std::string path = g_root + "/" + name;
        if (pos > text.size()) {
            ::unlink(path.c_str());
            continue;
        }
        size_t end = text.find("\n%%\n", pos);
        if (end == std::string::npos) end = text.size();
        const std::string file = text.substr(pos, end - pos + (end < text.size() ? 1 : 0));
        fuzz::write_file(path, reinterpret_cast<const uint8_t*>(file.data()), file.size());
        pos = end + 4;
    }

    hal::EurocDataset ds;
    std::string error;
    const bool ok = hal::load_euroc(g_root, ds, error);
    FUZZ_CHECK(ok == error.empty());
    FUZZ_CHECK(ds.problems.size() >= ds.skipped_rows);
    if (!ok) return 0;

    const CameraGeometry& c = ds.camera;
    FUZZ_CHECK(ds.width >= 64 && ds.height >= 64);
    FUZZ_CHECK(c.fx > 0 && c.fy > 0 && c.height_m > 0);
    FUZZ_CHECK(std::isfinite(c.cx) && std::isfinite(c.cy) && std::isfinite(ds.rate_hz));
    FUZZ_CHECK(ds.frames.size() >= 2);
    std::vector<hal::TimeNs> t;
    for (const hal::DatasetFrame& f : ds.frames) {
        t.push_back(f.t);
        FUZZ_CHECK(f.path.size() > g_root.size() + std::strlen("/mav0/cam0/data/"));
    }
    FUZZ_CHECK(increasing(t));
    t.clear();
    for (const ImuSample& s : ds.imu) {
        t.push_back(s.t);
        for (int i = 0; i < 3; ++i)
            FUZZ_CHECK(std::isfinite(s.gyro[i]) && std::isfinite(s.accel[i]));
        if (!s.accel_valid) FUZZ_CHECK(s.accel[0] == 0 && s.accel[1] == 0 && s.accel[2] == 0);
    }
    FUZZ_CHECK(increasing(t));
    t.clear();
    for (const MagSample& m : ds.mag) {
        t.push_back(m.t);
        for (double v : m.field)
            FUZZ_CHECK(std::isfinite(v));
    }
    FUZZ_CHECK(increasing(t));
    t.clear();
    for (const hal::GroundTruthPose& g : ds.groundtruth) {
        t.push_back(g.t);
        FUZZ_CHECK(std::isfinite(g.x) && std::isfinite(g.y) && std::isfinite(g.z));
    }
    FUZZ_CHECK(increasing(t));
    return 0;
}
