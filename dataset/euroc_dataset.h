// A recorded sequence in the EuRoC/ASL layout (as written by suelo record
// and by ../shared/tools/make_dataset.py):
//   mav0/cam0/data.csv      #timestamp [ns],filename
//   mav0/cam0/data/*.jpg|png
//   mav0/cam0/sensor.yaml   intrinsics, distortion_coefficients,
//                           height_above_floor_m, T_BS, resolution
//   mav0/imu0/data.csv      t, w_x, w_y, w_z [rad/s], a_x, a_y, a_z [m/s^2]
//   mav0/mag0/data.csv      t, m_x, m_y, m_z [gauss] (optional)
//   mav0/state_groundtruth_estimate0/data.csv  EuRoC ground truth (optional)
// Loading reads the index files only (frames are read one at a time during
// replay). Problems are reported as "file:line: reason"; a bad row is
// skipped and counted (timestamps must be 0 <= t < 2^62 ns and increasing,
// IMU values physically possible), a missing file or yaml key, a camera
// value out of its physical range, or camera and IMU time ranges that do
// not overlap make loading fail.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "base/camera_model.h"
#include "base/imu_sample.h"
#include "hal/clock.h"

namespace suelo::hal {

struct DatasetFrame {
    TimeNs t = 0;
    std::string path;  // absolute or relative to the working directory
};

struct GroundTruthPose {
    TimeNs t = 0;
    double x = 0, y = 0, z = 0, yaw = 0;
};

struct EurocDataset {
    std::string root;
    int width = 0, height = 0;
    double rate_hz = 0;
    CameraGeometry camera;
    std::vector<DatasetFrame> frames;
    std::vector<ImuSample> imu;
    std::vector<MagSample> mag;
    std::vector<GroundTruthPose> groundtruth;  // optional

    // Every skipped row, "file:line: reason", the first kMaxListedProblems of
    // them (a file of junk rows must not grow memory 50 bytes a byte).
    static constexpr size_t kMaxListedProblems = 1000;
    std::vector<std::string> problems;
    uint64_t problems_not_listed = 0;  // beyond kMaxListedProblems
    uint64_t skipped_rows = 0;
};

// Returns true when the dataset can be replayed (camera yaml complete, at
// least two frames); `error` says why not. Bad rows are skipped and listed
// in out.problems either way.
bool load_euroc(const std::string& root, EurocDataset& out, std::string& error);

// Keeps the part of a loaded dataset from `from_s` to `until_s` seconds
// after its first frame (until_s 0: to the end): its frames, IMU and
// magnetometer samples (the ground truth stays whole; it is looked up by
// time). The replay then starts where the robot was at from_s, as if put
// down there. False, with why, when fewer than two frames remain.
bool trim_euroc(EurocDataset& ds, double from_s, double until_s, std::string& error);

}  // namespace suelo::hal
