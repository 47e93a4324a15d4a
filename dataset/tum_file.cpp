#include "dataset/tum_file.h"

#include <sys/stat.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include "base/input_file.h"
#include "base/rotation.h"

namespace suelo::hal {
namespace {

// One pose line; "" or what is wrong with it.
std::string parse_line(const std::string& line, TumPose& p) {
    std::istringstream in(line);
    double v[8];
    for (double& x : v)
        if (!(in >> x) || !std::isfinite(x)) return "expected 8 numbers: t x y z qx qy qz qw";
    std::string rest;
    if (in >> rest) return "more than 8 values";
    if (!(v[0] >= 0 && v[0] < 4.6e9)) return "time outside 0..4.6e9 s";
    const double norm = std::sqrt(v[4] * v[4] + v[5] * v[5] + v[6] * v[6] + v[7] * v[7]);
    if (std::fabs(norm - 1.0) > 1e-3) return "quaternion not of unit length";
    p.t = static_cast<TimeNs>(std::llround(v[0] * 1e9));
    p.x = v[1];
    p.y = v[2];
    p.z = v[3];
    const Quaternion q{v[7], v[4], v[5], v[6]};
    p.roll = roll_of(q);
    p.pitch = pitch_of(q);
    p.yaw = yaw_of(q);
    return "";
}

}  // namespace

bool read_tum(const std::string& path, std::vector<TumPose>& out, std::string& error) {
    out.clear();
    InputFile in;
    if (!in.open(path, InputKind::kTrajectory)) return error = in.error(), false;
    std::string line;
    for (int n = 1; in.next_line(line); ++n) {
        const size_t start = line.find_first_not_of(" \t\r");
        if (start == std::string::npos || line[start] == '#') continue;
        TumPose p;
        std::string why = parse_line(line, p);
        if (why.empty() && !out.empty() && p.t <= out.back().t) why = "time not increasing";
        if (!why.empty()) {
            error = path + ":" + std::to_string(n) + ": " + why;
            return false;
        }
        out.push_back(p);
    }
    if (!in.error().empty()) return error = in.error(), false;
    return true;
}

}  // namespace suelo::hal
