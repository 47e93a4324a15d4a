#include "tests/support/dataset.h"

#include <png.h>
#include <sys/stat.h>
#include <turbojpeg.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace suelo::test {
namespace {

void mkdirs(const std::string& path) {
    std::string cur;
    std::stringstream ss(path);
    std::string part;
    while (std::getline(ss, part, '/')) {
        cur += part + "/";
        if (!part.empty()) mkdir(cur.c_str(), 0755);
    }
}

}  // namespace

std::string read_file(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

void write_file(const std::string& path, const std::string& bytes) {
    std::ofstream out(path, std::ios::binary);
    out << bytes;
}

Pose2 drive_pose(const DriveSpec& d, double t) {
    // At rest, then constant speed and yaw rate: an arc.
    if (t <= d.rest_s) return Pose2{};
    const double s = t - d.rest_s;
    if (std::fabs(d.yaw_rate) < 1e-12) return Pose2{d.speed * s, 0, 0};
    const double r = d.speed / d.yaw_rate, yaw = d.yaw_rate * s;
    return Pose2{r * std::sin(yaw), r * (1 - std::cos(yaw)), yaw};
}

// Gyro z at 100 Hz (the drive's rate, the bias, seeded white noise), then
// linearly resampled to d.imu_hz.
void write_imu(const std::string& root, const DriveSpec& d) {
    const std::string path = root + "/mav0/imu0/data.csv";
    std::vector<double> z;
    uint32_t rng = d.seed * 2654435761u + 1;
    for (int k = 0; k <= static_cast<int>(d.duration_s * 100) + 2; ++k) {
        double noise = 0;  // the sum of 12 uniforms: near-Gaussian, unit variance
        for (int i = 0; i < 12; ++i) {
            rng = rng * 1664525u + 1013904223u;
            noise += rng / 4294967296.0;
        }
        const double t = k * 0.01;
        z.push_back((t > d.rest_s ? d.yaw_rate : 0.0) + d.gyro_bias + d.gyro_noise * (noise - 6));
    }
    std::ofstream imu(path);
    imu << "#timestamp [ns],w_x,w_y,w_z,a_x,a_y,a_z\n";
    char line[200];
    const long long step = std::llround(1e9 / d.imu_hz);
    for (long long t = 0; t <= static_cast<long long>(z.size() - 1) * 10000000LL; t += step) {
        const size_t k = static_cast<size_t>(t / 10000000LL);
        const double f = static_cast<double>(t % 10000000LL) / 1e7;
        const double rate = k + 1 < z.size() ? z[k] + f * (z[k + 1] - z[k]) : z[k];
        std::snprintf(line, sizeof line, "%lld,0.0,0.0,%.9f,0.0,0.0,9.80665\n", t, rate);
        imu << line;
    }
}

WrittenDataset write_dataset(const std::string& root, const DriveSpec& d) {
    WrittenDataset w;
    CameraGeometry& cam = w.camera;
    cam.fx = cam.fy = 400.0;
    cam.cx = (d.width - 1) / 2.0;
    cam.cy = (d.height - 1) / 2.0;
    cam.height_m = 0.04;
    const std::string base = root + "/mav0";
    mkdirs(base + "/cam0/data");
    mkdirs(base + "/imu0");
    {
        std::ofstream y(base + "/cam0/sensor.yaml");
        y << "sensor_type: camera\nT_BS:\n  cols: 4\n  rows: 4\n"
             "  data: [0.0, -1.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, "
             "0.0, 1.0]\n"
          << "rate_hz: " << d.fps << "\nresolution: [" << d.width << ", " << d.height << "]\n"
          << "camera_model: pinhole\nintrinsics: [" << cam.fx << ", " << cam.fy << ", " << cam.cx
          << ", " << cam.cy << "]\ndistortion_model: radial-tangential\n"
          << "distortion_coefficients: [0.0, 0.0, 0.0, 0.0]\nheight_above_floor_m: " << cam.height_m
          << "\n";
    }
    FloorTexture tex(d.seed);
    vo::Image img(d.width, d.height);
    tjhandle tj = tjInitCompress();
    std::ofstream csv(base + "/cam0/data.csv");
    csv << "#timestamp [ns],filename\n";
    const int n = static_cast<int>(d.duration_s * d.fps);
    for (int k = 0; k < n; ++k) {
        const double t = 0.005 + k / d.fps;
        if (t >= d.gap_from_s && t < d.gap_until_s) continue;  // the camera's outage
        const Pose2 p = drive_pose(d, t);
        render_view(tex, p, cam, img);
        const long long ns = std::llround(t * 1e9);
        if (d.png) {
            const std::string name = std::to_string(ns) + ".png";
            png_image pi;
            std::memset(&pi, 0, sizeof pi);
            pi.version = PNG_IMAGE_VERSION;
            pi.width = static_cast<png_uint_32>(d.width);
            pi.height = static_cast<png_uint_32>(d.height);
            pi.format = PNG_FORMAT_GRAY;
            if (!png_image_write_to_file(&pi, (base + "/cam0/data/" + name).c_str(), 0, img.data(),
                                         d.width, nullptr))
                throw std::runtime_error(pi.message);
            csv << ns << "," << name << "\n";
            w.t.push_back(t);
            w.truth.push_back(p);
            continue;
        }
        unsigned char* jpeg = nullptr;
        unsigned long size = 0;
        if (tjCompress2(tj, img.data(), d.width, d.width, d.height, TJPF_GRAY, &jpeg, &size,
                        TJSAMP_GRAY, d.jpeg_quality, 0) != 0)
            throw std::runtime_error(tjGetErrorStr2(tj));
        const std::string name = std::to_string(ns) + ".jpg";
        write_file(base + "/cam0/data/" + name, std::string(reinterpret_cast<char*>(jpeg), size));
        tjFree(jpeg);
        csv << ns << "," << name << "\n";
        w.t.push_back(t);
        w.truth.push_back(p);
    }
    tjDestroy(tj);
    if (d.write_mag) {
        mkdirs(base + "/mag0");
        std::ofstream mag(base + "/mag0/data.csv");
        mag << "#timestamp [ns],m_x,m_y,m_z\n";
        char row[160];
        for (int k = 0; k * (1.0 / 30) <= d.duration_s; ++k) {
            const double t = k / 30.0, yaw = drive_pose(d, t).yaw;
            const double mx = 0.27 * std::cos(yaw) + d.mag_offset[0];
            const double my = -0.27 * std::sin(yaw) + d.mag_offset[1];
            const double mz = -0.29 + d.mag_offset[2];
            std::snprintf(row, sizeof row, "%lld,%.6f,%.6f,%.6f\n", std::llround(t * 1e9), mx, my,
                          mz);
            mag << row;
        }
    }
    if (d.write_groundtruth) {
        mkdirs(base + "/state_groundtruth_estimate0");
        std::ofstream gt(base + "/state_groundtruth_estimate0/data.csv");
        gt << "#timestamp, p_x, p_y, p_z, q_w, q_x, q_y, q_z, v_x, v_y, v_z, bw_x, bw_y, bw_z, "
              "ba_x, ba_y, ba_z\n";
        char row[200];
        for (int k = 0; k * 0.005 <= d.duration_s + 0.01; ++k) {
            const Pose2 p = drive_pose(d, k * 0.005);
            std::snprintf(row, sizeof row, "%lld,%.9f,%.9f,0,%.9f,0,0,%.9f,0,0,0,0,0,0,0,0,0\n",
                          static_cast<long long>(k) * 5000000LL, p.x, p.y, std::cos(p.yaw / 2),
                          std::sin(p.yaw / 2));
            gt << row;
        }
    }
    write_imu(root, d);
    return w;
}

}  // namespace suelo::test
