// The kernel test's IMU (tests/kernel/run.sh, inside the VM): a USB device
// on dummy_hcd's second controller, written through gadgetfs, that speaks
// the i2c-tiny-usb protocol (vendor control requests: GET_FUNC, SET_DELAY,
// I2C_IO with BEGIN/END flags, GET_STATUS), so that the kernel's
// i2c-tiny-usb driver makes it an i2c-dev adapter. Behind it sit the
// project's register-file emulators of the L3GD20H and the LSM303DLHC
// (hal/sim/st_emulators.h) at their addresses, sampled at 100 Hz: the
// firmware's I2C_RDWR transfers go through the kernel's i2c core, i2c-dev
// and the USB stack to them. (FunctionFS cannot serve this device: it
// routes interface requests by wIndex, and i2c-tiny-usb puts the I2C address
// there; gadgetfs hands every request it does not know to user space.)
//   kt_i2c_gadget GADGETFS_FILE [NAK_AFTER_S NAK_COUNT]
// From NAK_AFTER_S seconds on, NAK_COUNT transfers to the gyro are NAKed.
#include <fcntl.h>
#include <linux/usb/ch9.h>
#include <linux/usb/gadgetfs.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <thread>
#include <vector>

#include "hal/sim/st_emulators.h"

namespace suelo::kt {
namespace {

// i2c-tiny-usb's requests and status (drivers/i2c/busses/i2c-tiny-usb.c).
enum : uint8_t { kGetFunc = 1, kSetDelay = 2, kGetStatus = 3, kI2cIo = 4 };
constexpr uint8_t kIoBegin = 1, kIoEnd = 2;
enum : uint8_t { kStatusIdle = 0, kStatusAck = 1, kStatusNak = 2 };
constexpr uint32_t kFuncI2c = 0x00000001, kFuncSmbusEmul = 0x0eff0008;
constexpr uint16_t kI2cMRd = 0x0001;

std::vector<uint8_t> descriptors() {
    // Vendor class: gadgetfs then delegates every request, SET_CONFIGURATION too.
    const uint8_t config[18] = {9, USB_DT_CONFIG,    18, 0, 1, 1,    0, 0x80, 50,
                                9, USB_DT_INTERFACE, 0,  0, 0, 0xff, 0, 0,    0};
    const uint8_t device[18] = {
        18,   USB_DT_DEVICE, 0x00, 0x02, 0xff, 0, 0,
        64,   0x03,          0x04, 0x31, 0xc6,  // 0403:c631, an i2c-tiny-usb
        0x04, 0x01,          0,    0,    0,    1};
    std::vector<uint8_t> out(4, 0);              // tag 0
    out.insert(out.end(), config, config + 18);  // full speed
    out.insert(out.end(), config, config + 18);  // high speed
    out.insert(out.end(), device, device + 18);
    return out;
}

class TinyUsbBridge {
  public:
    TinyUsbBridge(double nak_after_s, int nak_count) : nak_after_s_(nak_after_s), naks_(nak_count) {
        bus_.attach(0x6b, gyro_);
        bus_.attach(0x19, accel_);
        bus_.attach(0x1e, mag_);
        t0_ = std::chrono::steady_clock::now();
    }
    // The chips' new samples: the robot at rest, level, heading north-ish.
    void sample() {
        std::lock_guard<std::mutex> lock(mutex_);
        gyro_.sample(0.0, 0.0, 0.0);
        accel_.sample(0.0, 0.0, 1.0);
        mag_.sample(0.25, 0.0, -0.4);
    }
    // One control request; the IN data to send (empty: none), false: stall.
    bool request(const usb_ctrlrequest& c, const std::vector<uint8_t>& out_data,
                 std::vector<uint8_t>& in_data);
    uint64_t transfers() const { return transfers_.load(); }
    uint64_t nakked() const { return nakked_.load(); }

  private:
    void io(uint8_t flags, uint16_t msg_flags, uint8_t address, const std::vector<uint8_t>& out,
            std::vector<uint8_t>& in, size_t len);
    bool nak_now();
    std::mutex mutex_;
    hal::I2cEmulator bus_;
    sim::L3gd20hEmulator gyro_;
    sim::Lsm303AccelEmulator accel_;
    sim::Lsm303MagEmulator mag_;
    std::vector<uint8_t> pending_tx_;  // a write message waiting for its read
    uint8_t status_ = kStatusIdle;
    double nak_after_s_;
    int naks_;
    std::chrono::steady_clock::time_point t0_;
    std::atomic<uint64_t> transfers_{0}, nakked_{0};
};

bool TinyUsbBridge::nak_now() {
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    if (naks_ <= 0 || nak_after_s_ <= 0 || t < nak_after_s_) return false;
    --naks_;
    nakked_.fetch_add(1);
    return true;
}

// One I2C message of a transfer. A write followed by a read (the register
// pointer, then the registers) is one emulator transfer, done at the read.
void TinyUsbBridge::io(uint8_t flags, uint16_t msg_flags, uint8_t address,
                       const std::vector<uint8_t>& out, std::vector<uint8_t>& in, size_t len) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (flags & kIoBegin) pending_tx_.clear();
    const bool known = address == 0x6b || address == 0x19 || address == 0x1e;
    const bool read = msg_flags & kI2cMRd;
    if (!read && !(flags & kIoEnd)) {  // the register pointer: wait for the read
        pending_tx_ = out;
        status_ = known ? kStatusAck : kStatusNak;
        return;
    }
    transfers_.fetch_add(1);
    in.assign(read ? len : 0, 0);
    int r = -ENXIO;
    if (!nak_now()) {
        const std::vector<uint8_t>& tx = read ? pending_tx_ : out;
        r = bus_.transfer(address, tx.empty() ? nullptr : tx.data(), tx.size(),
                          read ? in.data() : nullptr, read ? len : 0);
    }
    status_ = r < 0 ? kStatusNak : kStatusAck;
    if (std::getenv("KT_I2C_TRACE"))
        std::fprintf(stderr, "io 0x%02x tx %zu [%02x] rx %zu [%02x] r=%d\n", address,
                     pending_tx_.size(), pending_tx_.empty() ? 0 : pending_tx_[0], in.size(),
                     in.empty() ? 0 : in[0], r);
    pending_tx_.clear();
}

bool TinyUsbBridge::request(const usb_ctrlrequest& c, const std::vector<uint8_t>& out_data,
                            std::vector<uint8_t>& in_data) {
    in_data.clear();
    if ((c.bRequestType & USB_TYPE_MASK) == USB_TYPE_STANDARD &&
        c.bRequest == USB_REQ_SET_CONFIGURATION)
        return true;
    if ((c.bRequestType & USB_TYPE_MASK) != USB_TYPE_VENDOR) return false;
    switch (c.bRequest) {
        case kGetFunc: {
            const uint32_t f = kFuncI2c | kFuncSmbusEmul;  // little-endian on ARM
            in_data.assign(reinterpret_cast<const uint8_t*>(&f),
                           reinterpret_cast<const uint8_t*>(&f) + 4);
            return true;
        }
        case kSetDelay:
            return true;
        case kGetStatus: {
            std::lock_guard<std::mutex> lock(mutex_);
            in_data.assign(1, status_);
            return true;
        }
        default:
            break;
    }
    if ((c.bRequest & ~(kIoBegin | kIoEnd)) != kI2cIo) return false;
    io(c.bRequest & (kIoBegin | kIoEnd), c.wValue, static_cast<uint8_t>(c.wIndex), out_data,
       in_data, c.wLength);
    return true;
}

// Answers one SETUP event on gadgetfs's ep0: the OUT data is read first, an
// IN answer written, a 0-byte read acknowledges, a stall refuses.
void serve_setup(int fd, TinyUsbBridge& bridge, const usb_ctrlrequest& c) {
    std::vector<uint8_t> out, in;
    const bool dir_in = c.bRequestType & USB_DIR_IN;
    if (!dir_in && c.wLength > 0) {
        out.resize(c.wLength);
        const ssize_t n = ::read(fd, out.data(), out.size());
        if (n < 0)
            std::fprintf(stderr, "kt_i2c_gadget: ep0 OUT data (request 0x%02x, %u bytes): %s\n",
                         c.bRequest, c.wLength, std::strerror(errno));
        out.resize(n > 0 ? static_cast<size_t>(n) : 0);
    }
    const bool ok = bridge.request(c, out, in);
    if (dir_in) {
        if (ok) {
            if (::write(fd, in.data(), std::min<size_t>(in.size(), c.wLength)) < 0)
                std::fprintf(stderr, "kt_i2c_gadget: ep0 write: %s\n", std::strerror(errno));
        } else {
            uint8_t dummy;
            (void)!::read(fd, &dummy, 0);  // a read on an IN request stalls it
        }
    } else if (c.wLength == 0) {
        uint8_t dummy;
        if (ok)
            (void)!::read(fd, &dummy, 0);  // the status stage
        else
            (void)!::write(fd, &dummy, 0);  // a write on an OUT request stalls it
    }
}

int run(const char* path, TinyUsbBridge& bridge, const std::atomic<bool>& stop) {
    const int fd = ::open(path, O_RDWR);
    if (fd < 0)
        return std::fprintf(stderr, "kt_i2c_gadget: %s: %s\n", path, std::strerror(errno)), 1;
    const std::vector<uint8_t> d = descriptors();
    if (::write(fd, d.data(), d.size()) != static_cast<ssize_t>(d.size()))
        return std::fprintf(stderr, "kt_i2c_gadget: writing the descriptors: %s\n",
                            std::strerror(errno)),
               1;
    while (!stop.load()) {
        usb_gadgetfs_event ev[5];
        const ssize_t n = ::read(fd, ev, sizeof ev);
        if (n < 0 && (errno == EINTR || errno == EL2HLT)) continue;  // EL2HLT: a stall done
        if (n < 0) {
            std::fprintf(stderr, "kt_i2c_gadget: ep0 read: %s\n", std::strerror(errno));
            return 1;
        }
        for (size_t i = 0; i < static_cast<size_t>(n) / sizeof ev[0]; ++i)
            if (ev[i].type == GADGETFS_SETUP) serve_setup(fd, bridge, ev[i].u.setup);
    }
    ::close(fd);
    return 0;
}

}  // namespace
}  // namespace suelo::kt

int main(int argc, char** argv) {
    if (argc != 2 && argc != 4) {
        std::fprintf(stderr, "usage: kt_i2c_gadget GADGETFS_FILE [NAK_AFTER_S NAK_COUNT]\n");
        return 2;
    }
    suelo::kt::TinyUsbBridge bridge(argc == 4 ? std::atof(argv[2]) : 0,
                                    argc == 4 ? std::atoi(argv[3]) : 0);
    std::atomic<bool> stop{false};
    std::thread sampler([&] {
        auto next = std::chrono::steady_clock::now();
        while (!stop.load()) {
            bridge.sample();
            next += std::chrono::milliseconds(10);
            std::this_thread::sleep_until(next);
        }
    });
    const int rc = suelo::kt::run(argv[1], bridge, stop);
    stop.store(true);
    sampler.join();
    return rc;
}
