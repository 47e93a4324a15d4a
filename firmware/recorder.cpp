#include "firmware/recorder.h"

#include <dirent.h>
#include <fcntl.h>
#include <png.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>

#include "firmware/log.h"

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

void fsync_file(FILE* f) {
    if (!f) return;
    std::fflush(f);
    ::fdatasync(fileno(f));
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

Recorder::Recorder(const RecorderParams& p)
    : p_(p), slot_bytes_(static_cast<size_t>(p.width) * p.height + 4096) {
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
    FILE* y = std::fopen((mav + "/cam0/sensor.yaml").c_str(), "w");
    if (!y) {
        error = mav + "/cam0/sensor.yaml: " + std::strerror(errno);
        return -EIO;
    }
    const vo::CameraGeometry& c = p_.camera;
    std::fprintf(y,
                 "# suelo record: the camera as configured\nsensor_type: camera\n"
                 "T_BS:\n  cols: 4\n  rows: 4\n  data: [%.17g, %.17g, %.17g, %.17g, %.17g, "
                 "%.17g, %.17g, %.17g, %.17g, %.17g, %.17g, %.17g, 0.0, 0.0, 0.0, 1.0]\n"
                 "rate_hz: %.17g\nresolution: [%d, %d]\ncamera_model: pinhole\n"
                 "intrinsics: [%.17g, %.17g, %.17g, %.17g]\n"
                 "distortion_model: radial-tangential\n"
                 "distortion_coefficients: [%.17g, %.17g, %.17g, %.17g]\n"
                 "height_above_floor_m: %.17g\n",
                 c.R_bc[0], c.R_bc[1], c.R_bc[2], c.t_bc[0], c.R_bc[3], c.R_bc[4], c.R_bc[5],
                 c.t_bc[1], c.R_bc[6], c.R_bc[7], c.R_bc[8], c.t_bc[2], p_.fps, p_.width, p_.height,
                 c.fx, c.fy, c.cx, c.cy, c.k1, c.k2, c.p1, c.p2, c.height_m);
    if (std::fclose(y) != 0) {
        error = mav + "/cam0/sensor.yaml: write failed";
        return -EIO;
    }
    cam_csv_ = std::fopen((mav + "/cam0/data.csv").c_str(), "w");
    imu_csv_ = std::fopen((mav + "/imu0/data.csv").c_str(), "w");
    mag_csv_ = std::fopen((mav + "/mag0/data.csv").c_str(), "w");
    if (!cam_csv_ || !imu_csv_ || !mag_csv_) {
        error = mav + ": cannot create the index files: " + std::strerror(errno);
        return -EIO;
    }
    std::fprintf(cam_csv_, "#timestamp [ns],filename\n");
    std::fprintf(imu_csv_,
                 "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
                 "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n");
    std::fprintf(mag_csv_, "#timestamp [ns],m_x [gauss],m_y [gauss],m_z [gauss]\n");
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
    FrameMeta m{slot, f.timestamp, 0,
                f.format == hal::PixelFormat::kMjpeg ? Kind::kJpeg
                : f.format == hal::PixelFormat::kPng ? Kind::kPng
                                                     : Kind::kRawLuma};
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
        const uint8_t* src = slots_.data() + static_cast<size_t>(m.slot) * slot_bytes_;
        const bool raw = m.kind == FrameMeta::Kind::kRawLuma;
        const std::string name =
            std::to_string(m.t) + (m.kind == FrameMeta::Kind::kJpeg ? ".jpg" : ".png");
        const std::string path = data_dir_ + "/" + name;
        bool ok;
        if (raw) {
            png_image img{};
            img.version = PNG_IMAGE_VERSION;
            img.width = static_cast<png_uint_32>(p_.width);
            img.height = static_cast<png_uint_32>(p_.height);
            img.format = PNG_FORMAT_GRAY;
            ok = png_image_write_to_file(&img, path.c_str(), 0, src, p_.width, nullptr) != 0;
        } else {
            const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
            ok = fd >= 0 && ::write(fd, src, m.bytes) == static_cast<ssize_t>(m.bytes);
            if (fd >= 0) ok = ::close(fd) == 0 && ok;
        }
        free_.push(m.slot);
        if (!ok) {
            c_.write_errors.fetch_add(1, std::memory_order_relaxed);
            LOG_ERROR_RL("record", "%s: write failed: %s", path.c_str(), std::strerror(errno));
            continue;
        }
        std::fprintf(cam_csv_, "%lld,%s\n", static_cast<long long>(m.t), name.c_str());
        c_.frames.fetch_add(1, std::memory_order_relaxed);
        c_.bytes.fetch_add(m.bytes, std::memory_order_relaxed);
    }
    hal::ImuSample s;
    while (imu_q_.pop(s)) {
        any = true;
        if (s.accel_valid)
            std::fprintf(imu_csv_, "%lld,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n",
                         static_cast<long long>(s.t), s.gyro[0], s.gyro[1], s.gyro[2], s.accel[0],
                         s.accel[1], s.accel[2]);
        else  // the accelerometer was not delivering: say so, keep the gyro
            std::fprintf(imu_csv_, "%lld,%.17g,%.17g,%.17g,nan,nan,nan\n",
                         static_cast<long long>(s.t), s.gyro[0], s.gyro[1], s.gyro[2]);
        c_.imu.fetch_add(1, std::memory_order_relaxed);
    }
    hal::MagSample g;
    while (mag_q_.pop(g)) {
        any = true;
        std::fprintf(mag_csv_, "%lld,%.17g,%.17g,%.17g\n", static_cast<long long>(g.t), g.field[0],
                     g.field[1], g.field[2]);
        c_.mag.fetch_add(1, std::memory_order_relaxed);
    }
    return any;
}

void Recorder::sync_all() {
    for (FILE* f : {cam_csv_, imu_csv_, mag_csv_})
        fsync_file(f);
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
    bool ok = true;
    for (FILE** f : {&cam_csv_, &imu_csv_, &mag_csv_}) {
        if (*f && (std::ferror(*f) || std::fclose(*f) != 0)) ok = false;
        *f = nullptr;
    }
    if (!ok) c_.write_errors.fetch_add(1, std::memory_order_relaxed);
    return ok && c_.write_errors.load() == 0 ? 0 : -EIO;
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
    return s;
}

}  // namespace suelo
