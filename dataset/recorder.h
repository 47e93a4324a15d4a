// Records what the sensors deliver, in the EuRoC/ASL layout `suelo replay`
// reads, so any run on the robot (or in the simulator) can be replayed and
// tuned on a laptop:
//   DIR/mav0/cam0/data/<t_ns>.jpg  the MJPEG bytes as the camera sent them
//                                  (.png for raw GREY/YUYV frames, luma)
//   DIR/mav0/cam0/data.csv, sensor.yaml (the configured camera: intrinsics,
//                                  distortion, height, T_BS)
//   DIR/mav0/imu0/data.csv         gyro (rad/s) and accelerometer (m/s^2)
//   DIR/mav0/mag0/data.csv         magnetometer (gauss)
// The taps (a Camera and an ImuSource wrapped around the real ones) copy
// into preallocated slots and never block: a full queue drops the sample and
// counts it. A writer thread does the file I/O (through a FileWriter) and
// flushes the index files and fsyncs once a second. A frame's row goes into
// cam0/data.csv only once the frame file is whole; the first write that
// fails (a full disk) removes its file, flushes what came before and stops
// the recording with one error, while the taps keep passing everything
// through: what was written replays.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "base/camera_model.h"
#include "base/ring.h"
#include "dataset/record_files.h"
#include "hal/camera.h"
#include "hal/imu_source.h"

namespace suelo {

struct RecorderParams {
    std::string dir;
    int width = 640, height = 480;
    double fps = 90.0;
    CameraGeometry camera;
    // Wait for the writer instead of dropping: only for a simulated clock,
    // where no deadline is real (suelo sim --record).
    bool lossless = false;
};

struct RecorderStats {
    uint64_t frames = 0, frames_dropped = 0;
    uint64_t imu = 0, imu_dropped = 0;
    uint64_t mag = 0, mag_dropped = 0;
    uint64_t write_errors = 0;
    uint64_t frames_discarded = 0;  // offered after the recording stopped
    bool stopped = false;           // a write failed: see Recorder::error()
    uint64_t bytes = 0;
    uint64_t fsyncs = 0;
};

class Recorder {
  public:
    static constexpr int kSlots = 32;  // frames in flight (~0.35 s at 90 fps)

    // Writes through `files` (the real file system by default).
    Recorder(const RecorderParams& p, FileWriter& files);
    explicit Recorder(const RecorderParams& p) : Recorder(p, linux_file_writer()) {}
    ~Recorder();
    Recorder(const Recorder&) = delete;
    Recorder& operator=(const Recorder&) = delete;

    // Creates the tree (DIR must not exist or be empty), writes sensor.yaml
    // and starts the writer. 0, or -errno with `error` set.
    int open(std::string& error);
    // Drains everything queued, fsyncs and stops the writer. Returns 0, or
    // the -errno of the first write that failed (error() says which file).
    int close();
    // Why the recording stopped ("" while it has not): the file, the
    // reason and how many frames were kept. Read it after close().
    std::string error() const;

    // The taps: use these in place of the devices.
    hal::Camera& camera(hal::Camera& inner);
    hal::ImuSource& imu(hal::ImuSource& inner);
    RecorderStats stats() const;

  private:
    struct FrameMeta {
        int slot;
        hal::TimeNs t;
        size_t bytes;
        // The camera's MJPEG or a replayed image file's JPEG/PNG bytes,
        // written as they came (".jpg" / ".png"), or raw luma the writer
        // encodes as PNG.
        enum class Kind : uint8_t { kJpeg, kPng, kRawLuma } kind;
    };
    class CameraTap;
    class ImuTap;
    void offer_frame(const hal::Frame& f);
    void writer_main();
    int write_sensor_yaml(const std::string& path, std::string& error);
    bool drain();
    void write_frame(const FrameMeta& m);
    bool write_samples();
    void append_sample_row(IndexFile& csv, const char* row, int len, std::atomic<uint64_t>& count);
    void sync_all();
    void stop(const std::string& what, int err, const std::string& detail = "");
    void finish_index_files();
    template <typename Q>
    void wait_for_room(const Q& q) {
        while (q.size() >= Q::capacity())
            std::this_thread::sleep_for(std::chrono::microseconds(200));
    }

    RecorderParams p_;
    size_t slot_bytes_;
    std::vector<uint8_t> slots_;
    SpscRing<int, 2 * kSlots> free_;        // writer -> camera tap
    SpscRing<FrameMeta, 2 * kSlots> full_;  // camera tap -> writer
    SpscRing<hal::ImuSample, 4096> imu_q_;
    SpscRing<hal::MagSample, 1024> mag_q_;
    std::unique_ptr<CameraTap> cam_tap_;
    std::unique_ptr<ImuTap> imu_tap_;
    FileWriter& files_;
    IndexFile cam_csv_, imu_csv_, mag_csv_;
    std::vector<uint8_t> png_buf_;  // raw frames encoded for writing
    std::string data_dir_;
    // Writer thread only until stopped_ is set; read after that.
    bool failed_ = false;      // the recording stopped...
    bool discarding_ = false;  // ...and what is queued now is dropped
    int first_error_ = 0;
    std::string error_;
    std::atomic<bool> stopped_{false};
    std::thread writer_;
    std::atomic<bool> running_{false};
    struct Counters {
        std::atomic<uint64_t> frames{0}, frames_dropped{0}, imu{0}, mag{0}, write_errors{0},
            bytes{0}, fsyncs{0}, frames_discarded{0};
    } c_;
};

}  // namespace suelo
