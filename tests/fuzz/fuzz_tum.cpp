// TUM trajectory files (dataset/tum_file.h, `suelo mosaic --trajectory`):
// lines of "t x y z qx qy qz qw" with '#' comments, read by read_tum() from
// a file, which the target writes to a scratch file.
// Checks: a file read has at most one pose per line, times strictly
// increasing within 0..4.6e9 s, every value finite and the angles within
// +-pi; a refused one says why, naming the file.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "dataset/tum_file.h"
#include "tests/fuzz/fuzz_support.h"

using namespace suelo;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string& path = fuzz::scratch_file("tum");
    fuzz::write_file(path, data, size);
    std::vector<hal::TumPose> poses;
    std::string error;
    if (!hal::read_tum(path, poses, error)) {
        FUZZ_CHECK(error.rfind(path, 0) == 0 && error.size() > path.size() + 2);
        return 0;
    }
    const size_t lines = static_cast<size_t>(std::count(data, data + size, '\n')) + 1;
    FUZZ_CHECK(poses.size() <= lines);
    for (size_t i = 0; i < poses.size(); ++i) {
        const hal::TumPose& p = poses[i];
        FUZZ_CHECK(p.t >= 0 && p.t <= 4600000000000000000LL);
        FUZZ_CHECK(i == 0 || p.t > poses[i - 1].t);
        for (double v : {p.x, p.y, p.z})
            FUZZ_CHECK(std::isfinite(v));
        for (double a : {p.roll, p.pitch, p.yaw})
            FUZZ_CHECK(std::isfinite(a) && std::fabs(a) <= M_PI + 1e-9);
    }
    return 0;
}
