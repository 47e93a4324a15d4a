#include "dataset/euroc_dataset.h"

#include <sys/stat.h>

#include <algorithm>

#include "base/input_file.h"
#include "base/rotation.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <sstream>

namespace suelo::hal {
namespace {

std::string trim(const std::string& s) {
    size_t a = 0, b = s.size();
    while (a < b && (s[a] == ' ' || s[a] == '\t' || s[a] == '\r'))
        ++a;
    while (b > a && (s[b - 1] == ' ' || s[b - 1] == '\t' || s[b - 1] == '\r'))
        --b;
    return s.substr(a, b - a);
}

bool parse_double(const std::string& s, double& out) {
    const std::string t = trim(s);
    if (t.empty()) return false;
    char* end = nullptr;
    errno = 0;
    out = std::strtod(t.c_str(), &end);
    return errno == 0 && *end == '\0' && std::isfinite(out);
}

bool parse_i64(const std::string& s, int64_t& out) {
    const std::string t = trim(s);
    if (t.empty()) return false;
    char* end = nullptr;
    errno = 0;
    out = std::strtoll(t.c_str(), &end, 10);
    return errno == 0 && *end == '\0';
}

std::vector<std::string> split(const std::string& line, char sep) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string item;
    while (std::getline(ss, item, sep))
        f.push_back(item);
    if (!line.empty() && line.back() == sep) f.emplace_back();
    return f;
}

// The tiny subset of YAML the camera file uses: "key: scalar",
// "key: [a, b, c]", and T_BS's nested "data: [...]". Values by key.
std::map<std::string, std::string> read_flat_yaml(InputFile& in) {
    std::map<std::string, std::string> kv;
    std::string line, parent;
    while (in.next_line(line)) {
        const size_t hash = line.find('#');
        if (hash != std::string::npos) line = line.substr(0, hash);
        if (trim(line).empty()) continue;
        const bool nested = line[0] == ' ' || line[0] == '\t';
        const size_t colon = line.find(':');
        if (colon == std::string::npos) continue;
        const std::string key = trim(line.substr(0, colon)), value = trim(line.substr(colon + 1));
        if (!nested) parent = key;
        kv[nested ? parent + "." + key : key] = value;
    }
    return kv;
}

bool parse_list(const std::string& v, std::vector<double>& out) {
    out.clear();
    if (v.size() < 2 || v.front() != '[' || v.back() != ']') return false;
    for (const std::string& f : split(v.substr(1, v.size() - 2), ',')) {
        double d;
        if (!parse_double(f, d)) return false;
        out.push_back(d);
    }
    return true;
}

// Physical ranges of the camera file. Anything outside them is a typo or a
// broken writer, and would give a wrong trajectory (or an absurd allocation)
// without a word, so loading stops with the file, the key and the range.
constexpr int kMinSide = 64, kMaxSide = 4096;
constexpr double kMinHeightM = 0.005, kMaxHeightM = 1.0;
constexpr double kMinFocalPerWidth = 0.05, kMaxFocalPerWidth = 50.0;
constexpr double kMaxRadial = 10.0, kMaxTangential = 1.0;
constexpr double kMaxRateHz = 10000.0;
constexpr double kMaxMountOffsetM = 1.0, kRotationTolerance = 1e-3;
// Timestamps: non-negative and far from overflow when the replay adds
// periods and offsets to them (2^62 ns is 146 years).
constexpr TimeNs kMaxTimestampNs = TimeNs{1} << 62;
// Samples beyond any MEMS IMU's range (L3GD20H: 35 rad/s, LSM303DLHC: 16 g,
// 8.1 gauss): a corrupt row, not motion.
constexpr double kMaxGyroRadS = 100.0, kMaxAccelMs2 = 1000.0, kMaxFieldGauss = 100.0;

double norm3(const double* v) {
    return std::hypot(v[0], v[1], v[2]);  // no overflow for 1e300
}

std::string num(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.6g", v);
    return b;
}

bool in_range(double v, double lo, double hi) {
    return v >= lo && v <= hi;
}

// T_BS: the upper-left 3x3 a rotation (orthonormal, det +1, within
// kRotationTolerance), the translation bounded, the last row 0 0 0 1.
const char* check_mount(const std::vector<double>& m) {
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) {
            double dot = 0;
            for (int k = 0; k < 3; ++k)
                dot += m[k * 4 + r] * m[k * 4 + c];
            if (std::fabs(dot - (r == c ? 1.0 : 0.0)) > kRotationTolerance)
                return "rotation is not orthonormal (R^T R differs from I by more than 1e-3)";
        }
    const double det = m[0] * (m[5] * m[10] - m[6] * m[9]) - m[1] * (m[4] * m[10] - m[6] * m[8]) +
                       m[2] * (m[4] * m[9] - m[5] * m[8]);
    if (det < 0) return "rotation is a reflection (determinant -1)";
    for (int r = 0; r < 3; ++r)
        if (std::fabs(m[r * 4 + 3]) > kMaxMountOffsetM)
            return "translation out of range (each component within +-1 m)";
    if (std::fabs(m[12]) > 1e-6 || std::fabs(m[13]) > 1e-6 || std::fabs(m[14]) > 1e-6 ||
        std::fabs(m[15] - 1.0) > 1e-6)
        return "last row is not [0, 0, 0, 1]";
    return nullptr;
}

bool check_camera(const std::string& path, const std::vector<double>& intr,
                  const std::vector<double>& dist, double height, const std::vector<double>& res,
                  double rate, const std::vector<double>& tbs, std::string& error) {
    auto fail = [&](const char* key, const std::string& why) {
        error = path + ": " + key + ": " + why;
        return false;
    };
    for (double side : res)
        if (!in_range(side, kMinSide, kMaxSide) || side != std::floor(side))
            return fail("resolution",
                        "[" + num(res[0]) + ", " + num(res[1]) + "] out of range (whole numbers, " +
                            std::to_string(kMinSide) + ".." + std::to_string(kMaxSide) + " each)");
    const double w = res[0], h = res[1];
    if (!in_range(height, kMinHeightM, kMaxHeightM))
        return fail("height_above_floor_m", num(height) + " m out of range (0.005..1 m)");
    if (!(rate > 0 && rate <= kMaxRateHz))
        return fail("rate_hz", num(rate) + " out of range (0 < rate_hz <= 10000)");
    const double f_lo = kMinFocalPerWidth * w, f_hi = kMaxFocalPerWidth * w;
    for (int i = 0; i < 2; ++i)
        if (!in_range(intr[i], f_lo, f_hi))
            return fail("intrinsics", std::string(i == 0 ? "fx " : "fy ") + num(intr[i]) +
                                          " px out of range (" + num(f_lo) + ".." + num(f_hi) +
                                          ": 0.05..50 x the width)");
    if (!in_range(intr[2], 0, w) || !in_range(intr[3], 0, h))
        return fail("intrinsics", "principal point (" + num(intr[2]) + ", " + num(intr[3]) +
                                      ") outside the " + num(w) + " x " + num(h) + " image");
    for (int i = 0; i < 4; ++i) {
        const double lim = i < 2 ? kMaxRadial : kMaxTangential;
        if (std::fabs(dist[i]) > lim)
            return fail("distortion_coefficients",
                        std::string(i == 0   ? "k1 "
                                    : i == 1 ? "k2 "
                                    : i == 2 ? "p1 "
                                             : "p2 ") +
                            num(dist[i]) + " out of range (|k1|, |k2| <= 10, |p1|, |p2| <= 1)");
    }
    if (const char* why = check_mount(tbs)) return fail("T_BS", why);
    return true;
}

bool load_camera_yaml(const std::string& path, EurocDataset& ds, std::string& error) {
    InputFile in;
    if (!in.open(path, InputKind::kCameraYaml)) return error = in.error(), false;
    const auto kv = read_flat_yaml(in);
    if (!in.error().empty()) return error = in.error(), false;
    auto need = [&](const char* key, size_t n, std::vector<double>& vals) {
        auto it = kv.find(key);
        if (it == kv.end()) {
            error = path + ": missing key '" + key + "'";
            return false;
        }
        if (n == 1) {
            double d;
            if (!parse_double(it->second, d)) {
                error = path + ": " + key + ": not a number: '" + it->second + "'";
                return false;
            }
            vals.assign(1, d);
            return true;
        }
        if (!parse_list(it->second, vals) || vals.size() != n) {
            error = path + ": " + key + ": expected a list of " + std::to_string(n) +
                    " numbers, got '" + it->second + "'";
            return false;
        }
        return true;
    };
    std::vector<double> intr, dist, height, res, rate, tbs;
    if (!need("intrinsics", 4, intr) || !need("distortion_coefficients", 4, dist) ||
        !need("height_above_floor_m", 1, height) || !need("resolution", 2, res) ||
        !need("rate_hz", 1, rate) || !need("T_BS.data", 16, tbs))
        return false;
    if (kv.count("distortion_model") && kv.at("distortion_model") != "radial-tangential") {
        error = path + ": distortion_model: only radial-tangential is supported, got '" +
                kv.at("distortion_model") + "'";
        return false;
    }
    if (!check_camera(path, intr, dist, height[0], res, rate[0], tbs, error)) return false;
    CameraGeometry& c = ds.camera;
    c.fx = intr[0];
    c.fy = intr[1];
    c.cx = intr[2];
    c.cy = intr[3];
    c.k1 = dist[0];
    c.k2 = dist[1];
    c.p1 = dist[2];
    c.p2 = dist[3];
    c.height_m = height[0];
    for (int r = 0; r < 3; ++r) {
        for (int col = 0; col < 3; ++col)
            c.R_bc[r * 3 + col] = tbs[r * 4 + col];
        c.t_bc[r] = tbs[r * 4 + 3];
    }
    ds.width = static_cast<int>(res[0]);
    ds.height = static_cast<int>(res[1]);
    ds.rate_hz = rate[0];
    return true;
}

// "" or why an IMU row (gyro, accelerometer; the latter may be NaN) cannot
// be a measurement.
std::string imu_row_absurd(const double* v) {
    if (norm3(v) > kMaxGyroRadS)
        return "gyro |w| = " + num(norm3(v)) + " rad/s out of range (<= 100 rad/s)";
    if (!std::isnan(v[3]) && norm3(v + 3) > kMaxAccelMs2)
        return "accelerometer |a| = " + num(norm3(v + 3)) + " m/s^2 out of range (<= 1000 m/s^2)";
    return "";
}

// A CSV row's fields: the timestamp (after `last`, in range) into t, then
// `n` numbers into v (from `nan_from` on "nan" too), or with n < 0 one
// file name. "", or why the row cannot be read.
std::string parse_row(const std::vector<std::string>& f, int n, int nan_from, TimeNs last,
                      int64_t& t, double* v) {
    const size_t want = n < 0 ? 2 : static_cast<size_t>(n) + 1;
    if (f.size() != want)
        return "expected " + std::to_string(want) + " fields, got " + std::to_string(f.size());
    if (!parse_i64(f[0], t)) return "timestamp is not an integer: '" + trim(f[0]) + "'";
    if (t < 0 || t >= kMaxTimestampNs)
        return "timestamp " + std::to_string(t) + " out of range (0 <= t < 2^62 ns)";
    if (t <= last)
        return "timestamp " + std::to_string(t) + " does not increase (previous " +
               std::to_string(last) + ")";
    for (int i = 0; n > 0 && i < n; ++i) {
        if (i >= nan_from && trim(f[i + 1]) == "nan") {
            v[i] = std::nan("");
            continue;
        }
        if (!parse_double(f[i + 1], v[i]))
            return "field " + std::to_string(i + 2) + " is not a number: '" + trim(f[i + 1]) + "'";
    }
    if (n < 0 && trim(f[1]).empty()) return "empty file name";
    return "";
}

// Reads a numeric CSV: the first field a timestamp in ns, then `n` numbers
// (or, with n < 0, one file name). Calls add(t, fields, name) for each good
// row; add returns "", or why the values are absurd (the row is then
// skipped and reported). Fields from `nan_from` on may also be "nan" (a
// sensor that was not delivering: suelo record writes the accelerometer so).
template <typename Add>
bool read_csv(const std::string& path, InputKind kind, int n, EurocDataset& ds, std::string& error,
              Add add, int nan_from = 1 << 30) {
    InputFile in;
    if (!in.open(path, kind)) return error = in.error(), false;
    std::string line;
    int lineno = 0;
    TimeNs last = INT64_MIN;
    while (in.next_line(line)) {
        ++lineno;
        if (trim(line).empty() || trim(line)[0] == '#') continue;
        const auto f = split(line, ',');
        int64_t t = 0;
        double v[16] = {};
        std::string why = parse_row(f, n, nan_from, last, t, v);
        if (why.empty()) why = add(t, v, trim(f[1]));
        if (why.empty()) {
            last = t;
            continue;
        }
        if (ds.problems.size() < EurocDataset::kMaxListedProblems)
            ds.problems.push_back(path + ":" + std::to_string(lineno) + ": " + why);
        else
            ++ds.problems_not_listed;
        ++ds.skipped_rows;
    }
    if (!in.error().empty()) return error = in.error(), false;
    return true;
}

// Camera and IMU on different clocks (one from boot, one from the epoch,
// say) would have the replay step its 100 Hz loops across the difference;
// refuse, naming both ranges.
bool ranges_overlap(const std::string& base, const EurocDataset& ds, std::string& error) {
    if (ds.imu.empty()) return true;
    const TimeNs f0 = ds.frames.front().t, f1 = ds.frames.back().t;
    const TimeNs i0 = ds.imu.front().t, i1 = ds.imu.back().t;
    if (i1 >= f0 && i0 <= f1) return true;
    auto s = [](TimeNs t) {
        char b[32];
        std::snprintf(b, sizeof b, "%.3f", 1e-9 * static_cast<double>(t));
        return std::string(b);
    };
    error = base + "/cam0/data.csv and " + base +
            "/imu0/data.csv: the time ranges do not overlap (camera " + s(f0) + ".." + s(f1) +
            " s, IMU " + s(i0) + ".." + s(i1) + " s, " +
            num(1e-9 * (static_cast<double>(f0) - static_cast<double>(i0))) +
            " s apart): are they on different clocks?";
    return false;
}

// The optional files are optional only when absent: one that is there but
// refused (a FIFO, /dev/zero, 20 GB) stops the load with the reason.
bool absent(const std::string& path) {
    struct stat st {};
    return ::lstat(path.c_str(), &st) != 0 && errno == ENOENT;
}

// Ground truth rows beyond this (m) are no floor robot's: a corrupt row,
// which would make the loop error 0 % over thousands of km driven.
constexpr double kMaxTruthPositionM = 1000.0;

// The magnetometer and the ground truth, when there.
bool read_optional(const std::string& base, EurocDataset& ds, std::string& error) {
    const std::string mag_path = base + "/mag0/data.csv";
    if (!absent(mag_path) && !read_csv(mag_path, InputKind::kIndexCsv, 3, ds, error,
                                       [&](TimeNs t, const double* v, const std::string&) {
                                           if (norm3(v) > kMaxFieldGauss)
                                               return "field " + num(norm3(v)) +
                                                      " gauss out of range (|m| <= 100)";
                                           MagSample m;
                                           m.t = t;
                                           for (int i = 0; i < 3; ++i)
                                               m.field[i] = v[i];
                                           ds.mag.push_back(m);
                                           return std::string();
                                       }))
        return false;
    const std::string gt_path = base + "/state_groundtruth_estimate0/data.csv";
    if (absent(gt_path)) return true;
    return read_csv(gt_path, InputKind::kGroundTruthCsv, 16, ds, error,
                    [&](TimeNs t, const double* v, const std::string&) {
                        if (norm3(v) > kMaxTruthPositionM)
                            return "position " + num(norm3(v)) +
                                   " m out of range (within 1000 m of the origin)";
                        // p_x p_y p_z q_w q_x q_y q_z ...
                        GroundTruthPose g;
                        g.t = t;
                        g.x = v[0];
                        g.y = v[1];
                        g.z = v[2];
                        g.yaw = yaw_of(Quaternion{v[3], v[4], v[5], v[6]});
                        ds.groundtruth.push_back(g);
                        return std::string();
                    });
}

}  // namespace

bool load_euroc(const std::string& root, EurocDataset& ds, std::string& error) {
    ds = EurocDataset{};
    ds.root = root;
    const std::string base = root + "/mav0";
    if (!load_camera_yaml(base + "/cam0/sensor.yaml", ds, error)) return false;
    const std::string data_dir = base + "/cam0/data/";
    if (!read_csv(base + "/cam0/data.csv", InputKind::kIndexCsv, -1, ds, error,
                  [&](TimeNs t, const double*, const std::string& name) {
                      ds.frames.push_back(DatasetFrame{t, data_dir + name});
                      return std::string();
                  }))
        return false;
    if (ds.frames.size() < 2) {
        error = base + "/cam0/data.csv: needs at least two frames, has " +
                std::to_string(ds.frames.size());
        return false;
    }
    const std::string imu_path = base + "/imu0/data.csv";
    if (!read_csv(
            imu_path, InputKind::kImuCsv, 6, ds, error,
            [&](TimeNs t, const double* v, const std::string&) {
                if (const std::string why = imu_row_absurd(v); !why.empty()) return why;
                ImuSample s;
                s.t = t;
                for (int i = 0; i < 3; ++i) {
                    s.gyro[i] = v[i];
                    s.accel[i] = v[i + 3];
                    if (std::isnan(s.accel[i])) s.accel_valid = false;
                }
                if (!s.accel_valid)
                    for (double& a : s.accel)
                        a = 0.0;
                ds.imu.push_back(s);
                return std::string();
            },
            3)) {
        // An IMU is optional for vision-only replays; say so, do not fail.
        // One that is there but refused (a device, too large) stops the load.
        if (!absent(imu_path)) return false;
        ds.problems.push_back(error + " (no IMU: vision only)");
        error.clear();
    } else if (ds.imu.empty()) {  // there, but not one sample in it
        ds.problems.push_back(imu_path + ": no IMU samples in it (no IMU: vision only)");
    }
    if (!ranges_overlap(base, ds, error)) return false;
    return read_optional(base, ds, error);
}

namespace {

template <typename T>
void keep_between(std::vector<T>& v, TimeNs lo, TimeNs hi) {
    v.erase(std::remove_if(v.begin(), v.end(), [&](const T& e) { return e.t < lo || e.t > hi; }),
            v.end());
}

}  // namespace

bool trim_euroc(EurocDataset& ds, double from_s, double until_s, std::string& error) {
    if (ds.frames.empty()) return error = "no frames to trim", false;
    const TimeNs t0 = ds.frames.front().t, t1 = ds.frames.back().t;
    const double last_s = 1e-9 * static_cast<double>(t1 - t0);
    // In seconds first: a window past the end (or 1e300 s) never overflows.
    auto at = [&](double s) {
        return s >= last_s ? t1 : t0 + static_cast<TimeNs>(std::llround(std::max(0.0, s) * 1e9));
    };
    const TimeNs lo = at(from_s), hi = until_s > 0 ? at(until_s) : t1;
    keep_between(ds.frames, lo, hi);
    keep_between(ds.imu, lo, hi);
    keep_between(ds.mag, lo, hi);
    if (ds.frames.size() >= 2) return true;
    error = ds.root + ": from " + num(from_s) + " s" +
            (until_s > 0 ? " until " + num(until_s) + " s" : std::string()) +
            " leaves fewer than two frames (the recording lasts " + num(last_s) + " s)";
    return false;
}

}  // namespace suelo::hal
