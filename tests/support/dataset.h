// Writes small EuRoC/ASL datasets for the replay tests: frames rendered from
// the procedural floor along a known drive, JPEG-encoded with TurboJPEG, an
// IMU stream whose gyro z is the drive's yaw rate plus a constant bias, and
// the camera yaml. The drive starts with the robot at rest so the gyro bias
// calibration sees a still robot.
#pragma once

#include <string>
#include <vector>

#include "tests/support/render.h"

namespace suelo::test {

struct DriveSpec {
    int width = 320, height = 240;
    double fps = 90.0;
    double rest_s = 0.3;      // standing still first
    double duration_s = 1.0;  // total
    double speed = 0.02;      // m/s forward after the rest
    double yaw_rate = 0.3;    // rad/s after the rest
    double gyro_bias = 0.01;  // rad/s
    int jpeg_quality = 95;
    bool png = false;        // lossless PNG frames instead of JPEG
    bool write_mag = false;  // mav0/mag0 at 30 Hz: earth field seen from the pose + hard iron
    bool write_groundtruth = false;  // mav0/state_groundtruth_estimate0 at 200 Hz: the drive
    double mag_offset[3] = {0, 0, 0};
    uint32_t seed = 31;
    // The IMU: white gyro noise (rad/s) on 100 Hz samples, resampled
    // linearly to imu_hz (an IMU faster than the thesis's, as seen by a
    // recording resampled to it).
    double imu_hz = 100.0;
    double gyro_noise = 0.0;
    // A camera outage: no frame in [gap_from_s, gap_until_s) (the IMU whole).
    double gap_from_s = 0.0, gap_until_s = 0.0;
};

struct WrittenDataset {
    std::vector<double> t;     // frame times, s
    std::vector<Pose2> truth;  // pose at each frame
    CameraGeometry camera;
};

Pose2 drive_pose(const DriveSpec& d, double t);
WrittenDataset write_dataset(const std::string& root, const DriveSpec& d);
// mav0/imu0/data.csv alone, as write_dataset writes it for d (the same
// frames with another IMU).
void write_imu(const std::string& root, const DriveSpec& d);

std::string read_file(const std::string& path);
void write_file(const std::string& path, const std::string& bytes);

}  // namespace suelo::test
