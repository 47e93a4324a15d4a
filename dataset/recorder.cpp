#include "dataset/recorder.h"

#include <dirent.h>
#include <fcntl.h>
#include <png.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>

#include "base/log.h"
#include "drivers/image_file.h"

namespace suelo {
namespace {

int make_dir(const std::string& path, std::string& error) {
    if (::mkdir(path.c_str(), 0755) == 0 || errno == EEXIST) return 0;
    const int e = errno;
    error = path + ": cannot create: " + std::strerror(e);
    return -e;
}

// 1 when path does not exist or is an empty directory, 0 when it has
// entries, -errno when it cannot be read.
int dir_is_empty(const std::string& path) {
    DIR* d = opendir(path.c_str());
    if (!d) return errno == ENOENT ? 1 : -errno;
    int empty = 1;
    for (;;) {
        errno = 0;
        dirent* e = readdir(d);
        if (!e) {
            if (errno != 0) empty = -errno;
            break;
        }
        if (std::strcmp(e->d_name, ".") != 0 && std::strcmp(e->d_name, "..") != 0) {
            empty = 0;
            break;
        }
    }
    closedir(d);
    return empty;
}

int format_imu_row(char* row, size_t size, const hal::ImuSample& s) {
    const long long t = static_cast<long long>(s.t);
    if (s.accel_valid)
        return std::snprintf(row, size, "%lld,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", t, s.gyro[0],
                             s.gyro[1], s.gyro[2], s.accel[0], s.accel[1], s.accel[2]);
    // the accelerometer was not delivering: say so, keep the gyro
    return std::snprintf(row, size, "%lld,%.17g,%.17g,%.17g,nan,nan,nan\n", t, s.gyro[0], s.gyro[1],
                         s.gyro[2]);
}

}  // namespace

// The camera tap: hands frames through, offering a copy to the recorder.
class Recorder::CameraTap final : public hal::Camera {
  public:
    CameraTap(Recorder& r, hal::Camera& inner) : r_(r), inner_(inner) {}
    int start() override { return inner_.start(); }
    int stop() override { return inner_.stop(); }
    int dequeue(hal::Frame& out, hal::TimeNs timeout) override {
        const int res = inner_.dequeue(out, timeout);
        if (res == 0) r_.offer_frame(out);
        return res;
    }
    int requeue(const hal::Frame& f) override { return inner_.requeue(f); }
    const char* last_error() const override { return inner_.last_error(); }

  private:
    Recorder& r_;
    hal::Camera& inner_;
};

class Recorder::ImuTap final : public hal::ImuSource {
  public:
    ImuTap(Recorder& r, hal::ImuSource& inner) : r_(r), inner_(inner) {}
    int poll(hal::ImuSample& out) override {
        const int res = inner_.poll(out);
        if (res > 0) {
            if (r_.p_.lossless) r_.wait_for_room(r_.imu_q_);
            r_.imu_q_.push(out);  // a full queue counts the drop
        }
        return res;
    }
    int poll_mag(hal::MagSample& out) override {
        const int res = inner_.poll_mag(out);
        if (res > 0) {
            if (r_.p_.lossless) r_.wait_for_room(r_.mag_q_);
            r_.mag_q_.push(out);
        }
        return res;
    }

  private:
    Recorder& r_;
    hal::ImuSource& inner_;
};

Recorder::Recorder(const RecorderParams& p, FileWriter& files)
    : p_(p), slot_bytes_(static_cast<size_t>(p.width) * p.height + 4096), files_(files) {
    slots_.resize(slot_bytes_ * kSlots);
    for (int i = 0; i < kSlots; ++i)
        free_.push(i);
}

Recorder::~Recorder() {
    close();
}

hal::Camera& Recorder::camera(hal::Camera& inner) {
    cam_tap_ = std::make_unique<CameraTap>(*this, inner);
    return *cam_tap_;
}

hal::ImuSource& Recorder::imu(hal::ImuSource& inner) {
    imu_tap_ = std::make_unique<ImuTap>(*this, inner);
    return *imu_tap_;
}

int Recorder::write_sensor_yaml(const std::string& path, std::string& error) {
    const CameraGeometry& c = p_.camera;
    char y[2048];
    const int n =
        std::snprintf(y, sizeof y,
                      "# suelo record: the camera as configured\nsensor_type: camera\n"
                      "T_BS:\n  cols: 4\n  rows: 4\n  data: [%.17g, %.17g, %.17g, %.17g, %.17g, "
                      "%.17g, %.17g, %.17g, %.17g, %.17g, %.17g, %.17g, 0.0, 0.0, 0.0, 1.0]\n"
                      "rate_hz: %.17g\nresolution: [%d, %d]\ncamera_model: pinhole\n"
                      "intrinsics: [%.17g, %.17g, %.17g, %.17g]\n"
                      "distortion_model: radial-tangential\n"
                      "distortion_coefficients: [%.17g, %.17g, %.17g, %.17g]\n"
                      "height_above_floor_m: %.17g\n",
                      c.R_bc[0], c.R_bc[1], c.R_bc[2], c.t_bc[0], c.R_bc[3], c.R_bc[4], c.R_bc[5],
                      c.t_bc[1], c.R_bc[6], c.R_bc[7], c.R_bc[8], c.t_bc[2], p_.fps, p_.width,
                      p_.height, c.fx, c.fy, c.cx, c.cy, c.k1, c.k2, c.p1, c.p2, c.height_m);
    int r = files_.create(path.c_str());
    if (r >= 0) {
        const int fd = r;
        size_t written = 0;
        r = write_all(files_, fd, y, static_cast<size_t>(n), written);
        const int c2 = files_.close(fd);
        if (r == 0) r = c2;
    }
    if (r < 0) error = path + ": cannot write: " + std::strerror(-r);
    return r < 0 ? r : 0;
}

int Recorder::open(std::string& error) {
    const int empty = dir_is_empty(p_.dir);
    if (empty < 0) {
        error = p_.dir + ": cannot read: " + std::strerror(-empty);
        return empty;
    }
    if (empty == 0) {
        error = p_.dir + ": exists and is not empty; recordings are never overwritten";
        return -EEXIST;
    }
    const std::string mav = p_.dir + "/mav0";
    data_dir_ = mav + "/cam0/data";
    for (const std::string& d :
         {p_.dir, mav, mav + "/cam0", data_dir_, mav + "/imu0", mav + "/mag0"})
        if (const int r = make_dir(d, error); r < 0) return r;
    if (const int r = write_sensor_yaml(mav + "/cam0/sensor.yaml", error); r < 0) return r;
    const char* headers[3] = {
        "#timestamp [ns],filename\n",
        "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
        "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n",
        "#timestamp [ns],m_x [gauss],m_y [gauss],m_z [gauss]\n"};
    IndexFile* csvs[3] = {&cam_csv_, &imu_csv_, &mag_csv_};
    const std::string paths[3] = {mav + "/cam0/data.csv", mav + "/imu0/data.csv",
                                  mav + "/mag0/data.csv"};
    for (int i = 0; i < 3; ++i) {
        int r = csvs[i]->open(files_, paths[i]);
        if (r == 0) r = csvs[i]->append(headers[i], std::strlen(headers[i]));
        if (r == 0) r = csvs[i]->flush();
        if (r < 0) {
            error = paths[i] + ": cannot create: " + std::strerror(-r);
            return r;
        }
    }
    png_image img{};
    img.width = static_cast<png_uint_32>(p_.width);
    img.height = static_cast<png_uint_32>(p_.height);
    img.format = PNG_FORMAT_GRAY;
    png_buf_.resize(PNG_IMAGE_PNG_SIZE_MAX(img));
    running_.store(true);
    writer_ = std::thread([this] { writer_main(); });
    return 0;
}

void Recorder::offer_frame(const hal::Frame& f) {
    int slot;
    while (!free_.pop(slot)) {  // the writer is behind: drop, never wait...
        if (!p_.lossless) {
            c_.frames_dropped.fetch_add(1, std::memory_order_relaxed);
            return;
        }
        std::this_thread::sleep_for(std::chrono::microseconds(200));  // ...unless simulated
    }
    uint8_t* dst = slots_.data() + static_cast<size_t>(slot) * slot_bytes_;
    using Kind = FrameMeta::Kind;
    Kind kind = Kind::kRawLuma;
    if (f.format == hal::PixelFormat::kMjpeg)
        kind = Kind::kJpeg;
    else if (f.format == hal::PixelFormat::kImageFile)
        kind = drivers::image_file_kind(f.data, f.bytes) == drivers::ImageFileKind::kPng
                   ? Kind::kPng
                   : Kind::kJpeg;
    FrameMeta m{slot, f.timestamp, 0, kind};
    if (m.kind != Kind::kRawLuma) {
        m.bytes = std::min(f.bytes, slot_bytes_);
        std::memcpy(dst, f.data, m.bytes);
    } else {
        // Raw frames keep their luma (GREY as is, YUYV every other byte).
        const int bpp = f.format == hal::PixelFormat::kYuyv ? 2 : 1;
        for (int y = 0; y < p_.height && y < f.height; ++y) {
            const uint8_t* src = f.data + static_cast<size_t>(y) * f.stride;
            for (int x = 0; x < p_.width && x < f.width; ++x)
                dst[static_cast<size_t>(y) * p_.width + x] = src[bpp * x];
        }
        m.bytes = static_cast<size_t>(p_.width) * p_.height;
    }
    full_.push(m);
}

bool Recorder::drain() {
    bool any = false;
    FrameMeta m;
    while (full_.pop(m)) {
        any = true;
        if (failed_)
            c_.frames_discarded.fetch_add(1, std::memory_order_relaxed);
        else
            write_frame(m);
        free_.push(m.slot);
    }
    return write_samples() || any;
}

// The queued IMU and magnetometer samples into their index files.
bool Recorder::write_samples() {
    bool any = false;
    char row[256];
    hal::ImuSample s;
    while (imu_q_.pop(s)) {
        any = true;
        append_sample_row(imu_csv_, row, format_imu_row(row, sizeof row, s), c_.imu);
    }
    hal::MagSample g;
    while (mag_q_.pop(g)) {
        any = true;
        const int n =
            std::snprintf(row, sizeof row, "%lld,%.17g,%.17g,%.17g\n", static_cast<long long>(g.t),
                          g.field[0], g.field[1], g.field[2]);
        append_sample_row(mag_csv_, row, n, c_.mag);
    }
    return any;
}

void Recorder::append_sample_row(IndexFile& csv, const char* row, int len,
                                 std::atomic<uint64_t>& count) {
    if (discarding_ || len <= 0) return;
    const int r = csv.append(row, static_cast<size_t>(len));
    if (r == 0) {
        count.fetch_add(1, std::memory_order_relaxed);
    } else if (!failed_) {
        stop(csv.path(), r);
    }
}

// The frame file first, whole; only then its row in cam0/data.csv, so the
// index never names a file that is not all there.
void Recorder::write_frame(const FrameMeta& m) {
    const uint8_t* data = slots_.data() + static_cast<size_t>(m.slot) * slot_bytes_;
    size_t len = m.bytes;
    char name[40];
    std::snprintf(name, sizeof name, "%lld%s", static_cast<long long>(m.t),
                  m.kind == FrameMeta::Kind::kJpeg ? ".jpg" : ".png");
    const std::string path = data_dir_ + "/" + name;
    if (m.kind == FrameMeta::Kind::kRawLuma) {
        png_image img{};
        img.version = PNG_IMAGE_VERSION;
        img.width = static_cast<png_uint_32>(p_.width);
        img.height = static_cast<png_uint_32>(p_.height);
        img.format = PNG_FORMAT_GRAY;
        png_alloc_size_t size = png_buf_.size();
        if (!png_image_write_to_memory(&img, png_buf_.data(), &size, 0, data, p_.width, nullptr))
            return stop(path, -EIO, std::string(" (PNG encoding: ") + img.message + ")");
        data = png_buf_.data();
        len = size;
    }
    const int fd = files_.create(path.c_str());
    if (fd < 0) return stop(path, fd);
    size_t written = 0;
    int r = write_all(files_, fd, data, len, written);
    const int c = files_.close(fd);
    if (r == 0) r = c;
    if (r < 0) {
        files_.remove(path.c_str());  // a partial frame is no frame
        return stop(path, r,
                    " (" + std::to_string(written) + " of " + std::to_string(len) + " bytes)");
    }
    char row[64];
    const int n = std::snprintf(row, sizeof row, "%lld,%s\n", static_cast<long long>(m.t), name);
    if (const int a = cam_csv_.append(row, static_cast<size_t>(n)); a < 0) {
        files_.remove(path.c_str());  // its row is not in the index
        return stop(cam_csv_.path(), a);
    }
    c_.frames.fetch_add(1, std::memory_order_relaxed);
    c_.bytes.fetch_add(len, std::memory_order_relaxed);
}

// The first failed write ends the recording: what is in the index files so
// far is written out (rows that no longer fit take their frames with them),
// one error says why, and everything offered later is discarded.
void Recorder::stop(const std::string& what, int err, const std::string& detail) {
    if (failed_) return;
    failed_ = true;
    first_error_ = err;
    c_.write_errors.fetch_add(1, std::memory_order_relaxed);
    // The samples already queued were taken before the failure: keep them
    // (the writer may be behind the taps by a whole queue).
    write_samples();
    finish_index_files();
    discarding_ = true;
    error_ = what + ": " + std::strerror(-err) + detail + ": recording stopped; the " +
             std::to_string(c_.frames.load()) + " frames before it are kept";
    LOG_ERROR("record", "%s", error_.c_str());
    stopped_.store(true, std::memory_order_release);
}

void Recorder::finish_index_files() {
    if (cam_csv_.sync() < 0) {
        // The rows that could not be written: their frames go too.
        const std::string rest = cam_csv_.unwritten();
        for (size_t a = 0, b; a < rest.size(); a = b + 1) {
            b = rest.find('\n', a);
            if (b == std::string::npos) b = rest.size();
            const size_t comma = rest.find(',', a);
            if (comma == std::string::npos || comma > b) continue;
            files_.remove((data_dir_ + "/" + rest.substr(comma + 1, b - comma - 1)).c_str());
            c_.frames.fetch_sub(1, std::memory_order_relaxed);
        }
        cam_csv_.discard();
    }
    imu_csv_.sync();  // on failure cut back to whole rows: the IMU ends earlier
    mag_csv_.sync();
}

void Recorder::sync_all() {
    if (!failed_) {
        for (IndexFile* f : {&cam_csv_, &imu_csv_, &mag_csv_})
            if (const int r = f->sync(); r < 0) {
                stop(f->path(), r);
                break;
            }
    }
    // The frames' directory entries too.
    const int d = ::open(data_dir_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (d >= 0) {
        ::fsync(d);
        ::close(d);
    }
    c_.fsyncs.fetch_add(1, std::memory_order_relaxed);
}

void Recorder::writer_main() {
    auto last_sync = std::chrono::steady_clock::now();
    while (running_.load()) {
        if (!drain()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
        const auto now = std::chrono::steady_clock::now();
        if (now - last_sync >= std::chrono::seconds(1)) {
            sync_all();
            last_sync = now;
        }
    }
    drain();
    sync_all();
}

int Recorder::close() {
    if (!writer_.joinable()) return 0;
    running_.store(false);
    writer_.join();
    int r = 0;
    for (IndexFile* f : {&cam_csv_, &imu_csv_, &mag_csv_})
        if (const int c = f->close(); c < 0 && r == 0) r = c;
    if (failed_) return first_error_;
    if (r < 0) {
        c_.write_errors.fetch_add(1, std::memory_order_relaxed);
        error_ = std::string("closing the index files: ") + std::strerror(-r);
    }
    return r;
}

std::string Recorder::error() const {
    return stopped_.load(std::memory_order_acquire) || !writer_.joinable() ? error_ : "";
}

RecorderStats Recorder::stats() const {
    RecorderStats s;
    s.frames = c_.frames.load();
    s.frames_dropped = c_.frames_dropped.load();
    s.imu = c_.imu.load();
    s.imu_dropped = imu_q_.dropped();
    s.mag = c_.mag.load();
    s.mag_dropped = mag_q_.dropped();
    s.write_errors = c_.write_errors.load();
    s.bytes = c_.bytes.load();
    s.fsyncs = c_.fsyncs.load();
    s.frames_discarded = c_.frames_discarded.load();
    s.stopped = stopped_.load(std::memory_order_acquire);
    return s;
}

}  // namespace suelo
