// Every file suelo reads from outside (datasets, TUM trajectories, the
// configuration, routes, keys, maps, frames) is opened here: a regular file
// only, within the size and line-length bounds of its kind, and a refusal
// names the file and the reason. A FIFO, a device (/dev/zero as imu0/data.csv
// was read until 8.4 GB were resident) or a directory is refused at once,
// without waiting for a writer; a sparse 20 GB file before a byte is read.
// The bounds are the table below, generous for real recordings, finite.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace suelo {

enum class InputKind : uint8_t {
    kImuCsv,          // imu0/data.csv
    kIndexCsv,        // cam0/data.csv, mag0/data.csv
    kGroundTruthCsv,  // state_groundtruth_estimate0/data.csv
    kCameraYaml,      // cam0/sensor.yaml
    kTrajectory,      // a TUM file
    kConfig,          // --config
    kRoute,           // a waypoint file
    kSigningKey,      // the drive-command key
    kFrame,           // one frame image (JPEG, PNG)
    kFloorMap,        // --map (its own bound from map.max_keyframes, below this)
    kMosaic,          // suelo station --mosaic: a PNG of the floor
};

struct InputLimits {
    const char* what;    // "an IMU file", for the refusal
    uint64_t max_bytes;  // larger is refused before reading
    size_t max_line;     // longer lines are refused; 0: not read by lines
};

constexpr uint64_t kKiB = 1024, kMiB = kKiB * 1024, kGiB = kMiB * 1024;

// The one place the bounds are stated. An IMU row as suelo record writes it
// is ~90 bytes: 4 GiB is 13 hours at 1 kHz, 1.3 at 10 kHz. The frame bound
// is ReplayCamera's buffer (4 MiB: a 4096 x 4096 PNG of a floor compresses
// well below it).
constexpr InputLimits input_limits(InputKind kind) {
    switch (kind) {
        case InputKind::kImuCsv:
            return {"an IMU file", 4 * kGiB, 4 * kKiB};
        case InputKind::kIndexCsv:
            return {"an index file", 1 * kGiB, 4 * kKiB};
        case InputKind::kGroundTruthCsv:
            return {"a ground truth file", 2 * kGiB, 4 * kKiB};
        case InputKind::kCameraYaml:
            return {"a camera file", 64 * kKiB, 4 * kKiB};
        case InputKind::kTrajectory:
            return {"a trajectory", 2 * kGiB, 4 * kKiB};
        case InputKind::kConfig:
            return {"a configuration file", 1 * kMiB, 4 * kKiB};
        case InputKind::kRoute:
            return {"a route file", 16 * kMiB, 4 * kKiB};
        case InputKind::kSigningKey:
            return {"a signing key file", 80, 0};
        case InputKind::kFrame:
            return {"a frame", 4 * kMiB, 0};
        case InputKind::kFloorMap:
            return {"a floor map", 40 * kGiB, 0};
        case InputKind::kMosaic:
            return {"a mosaic", 256 * kMiB, 0};
    }
    return {"a file", 0, 0};
}

enum class InputRefusal : uint8_t {
    kNone,
    kCannotOpen,   // open(2) failed: its errno says why (ENOENT: missing)
    kNotRegular,   // a FIFO, device, directory or socket
    kTooLarge,     // over the kind's max_bytes (or the caller's tighter bound)
    kLineTooLong,  // a line over max_line bytes
    kReadError,    // read(2) failed, or the file grew past its bound while read
};

struct InputOpen {
    int fd = -1;  // the caller's to close; -1 when refused
    InputRefusal refusal = InputRefusal::kNone;
    int sys_errno = 0;
    unsigned mode = 0;  // of what was opened (for file_type_name)
    uint64_t size = 0;
};

// The checks of InputFile::open without allocating (the replay's frame
// loop reads its frames through it). max_bytes 0: the kind's bound.
InputOpen open_input(const char* path, InputKind kind, uint64_t max_bytes = 0);

// A file read from outside, open for reading; closed by the destructor.
class InputFile {
  public:
    using Refusal = InputRefusal;

    InputFile() = default;
    ~InputFile();
    InputFile(const InputFile&) = delete;
    InputFile& operator=(const InputFile&) = delete;

    // Opens `path` as `kind` allows (never blocking: O_NONBLOCK, then fstat
    // of what was opened). `max_bytes` tightens the kind's bound (0: the
    // kind's). False with error() = "path: reason".
    bool open(const std::string& path, InputKind kind, uint64_t max_bytes = 0);
    // The next line without its '\n' (a '\r' before it is kept, as
    // std::getline keeps it); a last line without '\n' counts. False at the
    // end of the file, or on a refusal (error() then non-empty).
    bool next_line(std::string& line);
    // The rest of the file, whole (each line within the bound when the kind
    // has one). False with error().
    bool read_all(std::string& out);
    // Up to n raw bytes; 0 at the end, -1 on a refusal.
    ptrdiff_t read(void* buf, size_t n);

    const std::string& error() const { return error_; }
    Refusal refusal() const { return refusal_; }
    int sys_errno() const { return errno_; }
    bool missing() const;  // could not be opened because it does not exist
    int line_number() const { return line_; }
    uint64_t size() const { return size_; }  // at open, from fstat
    int fd() const { return fd_; }           // for the caller's own fstat checks

  private:
    bool refuse(Refusal why, const std::string& text);
    bool fill();

    int fd_ = -1;
    std::string path_;
    InputLimits limits_{"a file", 0, 0};
    uint64_t max_bytes_ = 0, size_ = 0, read_ = 0;
    std::string buf_;
    size_t pos_ = 0;
    bool eof_ = false, ended_line_ = false;
    int line_ = 0, errno_ = 0;
    Refusal refusal_ = Refusal::kNone;
    std::string error_;
};

// What a file's mode makes it, for refusals: "a FIFO", "a directory", ...
const char* file_type_name(unsigned mode);

// The whole of a text file: InputFile::open and read_all. False with
// error ("path: reason").
bool read_input_file(const std::string& path, InputKind kind, std::string& out, std::string& error);

}  // namespace suelo
