#include "hal/replay/euroc_dataset.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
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
std::map<std::string, std::string> read_flat_yaml(std::ifstream& in) {
    std::map<std::string, std::string> kv;
    std::string line, parent;
    while (std::getline(in, line)) {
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

bool load_camera_yaml(const std::string& path, EurocDataset& ds, std::string& error) {
    std::ifstream in(path);
    if (!in) {
        error = path + ": cannot open: " + std::strerror(errno);
        return false;
    }
    const auto kv = read_flat_yaml(in);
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
    if (height[0] <= 0 || intr[0] <= 0 || intr[1] <= 0 || res[0] < 64 || res[1] < 64) {
        error = path + ": intrinsics, resolution or height_above_floor_m out of range";
        return false;
    }
    vo::CameraGeometry& c = ds.camera;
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

// Reads a numeric CSV: the first field a timestamp in ns, then `n` numbers
// (or, with n < 0, one file name). Calls add(t, fields) for each good row.
template <typename Add>
// Fields from `nan_from` on may also be "nan" (a sensor that was not
// delivering: suelo record writes the accelerometer so).
bool read_csv(const std::string& path, int n, EurocDataset& ds, std::string& error, Add add,
              int nan_from = 1 << 30) {
    std::ifstream in(path);
    if (!in) {
        error = path + ": cannot open: " + std::strerror(errno);
        return false;
    }
    std::string line;
    int lineno = 0;
    TimeNs last = INT64_MIN;
    auto skip = [&](const std::string& why) {
        ds.problems.push_back(path + ":" + std::to_string(lineno) + ": " + why);
        ++ds.skipped_rows;
    };
    while (std::getline(in, line)) {
        ++lineno;
        if (trim(line).empty() || trim(line)[0] == '#') continue;
        const auto f = split(line, ',');
        const size_t want = n < 0 ? 2 : static_cast<size_t>(n) + 1;
        if (f.size() != want) {
            skip("expected " + std::to_string(want) + " fields, got " + std::to_string(f.size()));
            continue;
        }
        int64_t t;
        if (!parse_i64(f[0], t)) {
            skip("timestamp is not an integer: '" + trim(f[0]) + "'");
            continue;
        }
        if (t <= last) {
            skip("timestamp " + std::to_string(t) + " does not increase (previous " +
                 std::to_string(last) + ")");
            continue;
        }
        double v[16] = {};
        bool ok = true;
        for (int i = 0; n > 0 && i < n; ++i) {
            if (i >= nan_from && trim(f[i + 1]) == "nan") {
                v[i] = std::nan("");
                continue;
            }
            if (!parse_double(f[i + 1], v[i])) {
                skip("field " + std::to_string(i + 2) + " is not a number: '" + trim(f[i + 1]) +
                     "'");
                ok = false;
                break;
            }
        }
        if (!ok) continue;
        if (n < 0 && trim(f[1]).empty()) {
            skip("empty file name");
            continue;
        }
        last = t;
        add(t, v, trim(f[1]));
    }
    return true;
}

}  // namespace

bool load_euroc(const std::string& root, EurocDataset& ds, std::string& error) {
    ds = EurocDataset{};
    ds.root = root;
    const std::string base = root + "/mav0";
    if (!load_camera_yaml(base + "/cam0/sensor.yaml", ds, error)) return false;
    const std::string data_dir = base + "/cam0/data/";
    if (!read_csv(base + "/cam0/data.csv", -1, ds, error,
                  [&](TimeNs t, const double*, const std::string& name) {
                      ds.frames.push_back(DatasetFrame{t, data_dir + name});
                  }))
        return false;
    if (ds.frames.size() < 2) {
        error = base + "/cam0/data.csv: needs at least two frames, has " +
                std::to_string(ds.frames.size());
        return false;
    }
    if (!read_csv(
            base + "/imu0/data.csv", 6, ds, error,
            [&](TimeNs t, const double* v, const std::string&) {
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
            },
            3)) {
        // An IMU is optional for vision-only replays; say so, do not fail.
        ds.problems.push_back(error + " (no IMU: vision only)");
        error.clear();
    }
    std::string mag_error;
    std::ifstream probe(base + "/mag0/data.csv");
    if (probe) {
        read_csv(base + "/mag0/data.csv", 3, ds, mag_error,
                 [&](TimeNs t, const double* v, const std::string&) {
                     MagSample m;
                     m.t = t;
                     for (int i = 0; i < 3; ++i)
                         m.field[i] = v[i];
                     ds.mag.push_back(m);
                 });
    }
    const std::string gt_path = base + "/state_groundtruth_estimate0/data.csv";
    std::ifstream gt_probe(gt_path);
    if (gt_probe) {
        std::string gt_error;
        read_csv(gt_path, 16, ds, gt_error, [&](TimeNs t, const double* v, const std::string&) {
            // p_x p_y p_z q_w q_x q_y q_z ...
            GroundTruthPose g;
            g.t = t;
            g.x = v[0];
            g.y = v[1];
            g.z = v[2];
            g.yaw =
                std::atan2(2 * (v[3] * v[6] + v[4] * v[5]), 1 - 2 * (v[5] * v[5] + v[6] * v[6]));
            ds.groundtruth.push_back(g);
        });
    }
    return true;
}

}  // namespace suelo::hal
