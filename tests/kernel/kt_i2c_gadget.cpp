// The kernel test's IMU (tests/kernel/run.sh, inside the VM): a USB device
// on dummy_hcd's second controller, written through gadgetfs, that speaks
// the Diolan U2C-12 protocol over two bulk endpoints (one byte a command:
// START, PUT_BYTE_ACK, GET_BYTE_ACK, REPEATED_START, STOP, ...; one
// response packet a command, its last byte the result code), so that the
// kernel's i2c-diolan-u2c driver makes it an i2c-dev adapter. Behind it sit
// the project's register-file emulators of the L3GD20H and the LSM303DLHC
// (hal/sim/st_emulators.h) at their addresses, sampled at 100 Hz: the
// firmware's I2C_RDWR transfers go through the kernel's i2c core, i2c-dev
// and the USB stack to them.
//
// Why bulk and not i2c-tiny-usb's control requests: gadgetfs takes a control
// OUT request's data stage at once, and dummy_hcd completes the host's
// request there, before user space has read it. The host's next request (the
// status) then makes gadgetfs drop the first one's event or data ("previous
// request timed out"): about one register pointer in three was lost.
// FunctionFS would hold the data stage for user space, but it routes
// interface requests by wIndex, where i2c-tiny-usb puts the I2C address.
// A bulk OUT transfer instead waits until user space has queued its read.
//   kt_i2c_gadget GADGETFS_EP0 [NAK_AFTER_S NAK_COUNT]
// From NAK_AFTER_S seconds on, NAK_COUNT transfers to the gyro are NAKed at
// their address.
#include <fcntl.h>
#include <linux/usb/ch9.h>
#include <linux/usb/gadgetfs.h>
#include <pthread.h>
#include <sched.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "hal/sim/st_emulators.h"

namespace suelo::kt {
namespace {

// The U2C-12's commands and result codes (drivers/i2c/busses/i2c-diolan-u2c.c).
enum : uint8_t {
    kGetFwVersion = 0x0a,
    kGetSerial = 0x0b,
    kStart = 0x0c,
    kStop = 0x0d,
    kRepeatedStart = 0x0e,
    kPutByteAck = 0x13,
    kGetByteAck = 0x14,
    kSetSpeed = 0x1b,
    kSetClkSync = 0x24,
    kSetClkSyncTo = 0x26,
};
enum : uint8_t { kRespOk = 0x00, kRespFailed = 0x01, kRespNotImpl = 0x06, kRespNack = 0x07 };
constexpr uint8_t kEpOut = 0x02, kEpIn = 0x84;  // the U2C-12's, as the driver expects

void put_endpoint(std::vector<uint8_t>& out, uint8_t address, uint16_t max_packet) {
    const uint8_t ep[7] = {7,
                           USB_DT_ENDPOINT,
                           address,
                           USB_ENDPOINT_XFER_BULK,
                           static_cast<uint8_t>(max_packet & 0xff),
                           static_cast<uint8_t>(max_packet >> 8),
                           0};
    out.insert(out.end(), ep, ep + 7);
}

// One configuration: interface 0, bulk OUT then bulk IN (the driver takes
// endpoint[0] as its OUT and endpoint[1] as its IN).
void put_config(std::vector<uint8_t>& out, uint16_t max_packet) {
    const uint8_t config[9] = {9, USB_DT_CONFIG, 32, 0, 1, 1, 0, 0x80, 50};
    const uint8_t intf[9] = {9, USB_DT_INTERFACE, 0, 0, 2, 0xff, 0, 0, 0};
    out.insert(out.end(), config, config + 9);
    out.insert(out.end(), intf, intf + 9);
    put_endpoint(out, kEpOut, max_packet);
    put_endpoint(out, kEpIn, max_packet);
}

std::vector<uint8_t> descriptors() {
    const uint8_t device[18] = {
        18,   USB_DT_DEVICE, 0x00, 0x02, 0xff, 0, 0,
        64,   0xbf,          0x0a, 0x70, 0x33,  // 0abf:3370, a Diolan U2C-12
        0x00, 0x01,          0,    0,    0,    1};
    std::vector<uint8_t> out(4, 0);  // tag 0
    put_config(out, 64);             // full speed
    put_config(out, 512);            // high speed
    out.insert(out.end(), device, device + 18);
    return out;
}

// An endpoint file's configuration: tag 1, then its full and high speed
// descriptors.
std::vector<uint8_t> endpoint_config(uint8_t address) {
    std::vector<uint8_t> out(4, 0);
    out[0] = 1;
    put_endpoint(out, address, 64);
    put_endpoint(out, address, 512);
    return out;
}

class U2cBridge {
  public:
    U2cBridge(double nak_after_s, int nak_count) : nak_after_s_(nak_after_s), naks_(nak_count) {
        bus_.attach(0x6b, gyro_);
        bus_.attach(0x19, accel_);
        bus_.attach(0x1e, mag_);
        t0_ = std::chrono::steady_clock::now();
    }
    // The chips' new samples, each axis a different value so that a burst
    // read shows every byte in its place (tests/kernel/kt_i2c.cpp checks them).
    void sample() {
        std::lock_guard<std::mutex> lock(mutex_);
        gyro_.sample(0.7, -1.4, 2.1);     // 10, -20, 30 LSB at 70 mdps
        accel_.sample(0.01, -0.02, 1.0);  // 160, -320, 16000 (12 bits << 4)
        mag_.sample(0.25, 0.0, -0.4);
    }
    // One bulk OUT packet of commands; one response packet each.
    void commands(const uint8_t* c, size_t n, std::vector<std::vector<uint8_t>>& responses);
    uint64_t transfers() const { return transfers_.load(); }
    uint64_t nakked() const { return nakked_.load(); }

  private:
    enum class Phase { kIdle, kAddress, kWrite, kRead };
    size_t command(const uint8_t* c, size_t n, std::vector<uint8_t>& response);
    uint8_t put_byte(uint8_t b);
    std::vector<uint8_t> get_byte();
    void stop();
    bool nak_now();

    std::mutex mutex_;
    hal::I2cEmulator bus_;
    sim::L3gd20hEmulator gyro_;
    sim::Lsm303AccelEmulator accel_;
    sim::Lsm303MagEmulator mag_;
    Phase phase_ = Phase::kIdle;
    uint8_t address_ = 0;
    std::vector<uint8_t> written_;  // the write message's bytes (a register pointer)
    bool written_used_ = false;     // taken as the pointer of a read
    bool reading_ = false;          // the read message has begun
    double nak_after_s_;
    int naks_;
    std::chrono::steady_clock::time_point t0_;
    std::atomic<uint64_t> transfers_{0}, nakked_{0};
};

bool U2cBridge::nak_now() {
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    if (naks_ <= 0 || nak_after_s_ <= 0 || t < nak_after_s_) return false;
    --naks_;
    nakked_.fetch_add(1);
    return true;
}

// A byte after a (repeated) start is the address; after a write address, data.
uint8_t U2cBridge::put_byte(uint8_t b) {
    if (phase_ == Phase::kWrite) {
        written_.push_back(b);
        return kRespOk;
    }
    if (phase_ != Phase::kAddress) return kRespFailed;
    const uint8_t address = b >> 1;
    const bool read = b & 1;
    const bool known = address == 0x6b || address == 0x19 || address == 0x1e;
    if (!known || (address == 0x6b && nak_now())) {
        phase_ = Phase::kIdle;
        return kRespNack;
    }
    if (!read) stop();  // a write after a write: the first one happens now
    address_ = address;
    phase_ = read ? Phase::kRead : Phase::kWrite;
    reading_ = false;
    return kRespOk;
}

// The read message's bytes, one a command: the first sets the register
// pointer from the write before it, the rest go on from the chip's pointer
// (its auto-increment), as one burst would.
std::vector<uint8_t> U2cBridge::get_byte() {
    if (phase_ != Phase::kRead) return {kRespFailed};
    uint8_t v = 0;
    const bool first = !reading_;
    const bool pointer = first && !written_.empty() && !written_used_;
    const int r = bus_.transfer(address_, pointer ? written_.data() : nullptr,
                                pointer ? written_.size() : 0, &v, 1);
    if (pointer) written_used_ = true;
    reading_ = true;
    if (first) transfers_.fetch_add(1);
    return {v, r < 0 ? kRespNack : kRespOk};
}

// The end of a transfer: a write message not taken as a pointer is written.
void U2cBridge::stop() {
    if (!written_.empty() && !written_used_) {
        bus_.transfer(address_, written_.data(), written_.size(), nullptr, 0);
        transfers_.fetch_add(1);
    }
    written_.clear();
    written_used_ = false;
    reading_ = false;
}

// One command; returns its length in bytes (0: unknown, stop parsing).
size_t U2cBridge::command(const uint8_t* c, size_t n, std::vector<uint8_t>& response) {
    response.clear();
    const uint8_t arg = n > 1 ? c[1] : 0;
    switch (c[0]) {
        case kStart:
            stop();
            phase_ = Phase::kAddress;
            return response.push_back(kRespOk), 1;
        case kRepeatedStart:  // the write before it stays: a read's pointer
            phase_ = Phase::kAddress;
            return response.push_back(kRespOk), 1;
        case kStop:
            stop();
            phase_ = Phase::kIdle;
            return response.push_back(kRespOk), 1;
        case kPutByteAck:
            return n < 2 ? 0 : (response.push_back(put_byte(arg)), 2);
        case kGetByteAck:
            return n < 2 ? 0 : (response = get_byte(), 2);
        case kGetFwVersion:
            return response = {1, 0, kRespOk}, 1;
        case kGetSerial:
            return response = {0x26, 0, 0, 0, kRespOk}, 1;
        case kSetSpeed:
        case kSetClkSync:
            return n < 2 ? 0 : (response.push_back(kRespOk), 2);
        case kSetClkSyncTo:
            return n < 3 ? 0 : (response.push_back(kRespOk), 3);
        default:
            return 0;
    }
}

void U2cBridge::commands(const uint8_t* c, size_t n, std::vector<std::vector<uint8_t>>& responses) {
    std::lock_guard<std::mutex> lock(mutex_);
    responses.clear();
    while (n > 0) {
        std::vector<uint8_t> response;
        const size_t used = command(c, n, response);
        if (used == 0) {
            std::fprintf(stderr, "kt_i2c_gadget: unknown command 0x%02x\n", c[0]);
            responses.push_back({kRespNotImpl});
            return;
        }
        responses.push_back(std::move(response));
        c += used;
        n -= used;
    }
}

// The bulk endpoints: a reader that always has a read queued on the OUT
// endpoint (a packet of commands), and a writer that sends their responses
// one IN packet each. The host waits 100 ms for each response; when it gives
// up (qemu descheduled for that long), it drains the rest of the batch and
// goes on, so once a new batch has come in, every response of the old one
// not yet sent is stale: the reader cancels the writer's pending write with
// a signal (gadgetfs dequeues an interrupted request) before the host's next
// IN can take it, and the writer starts on the new batch. Without that, one
// late answer left the writer blocked on a response nobody read and every
// transfer after it timed out.
class BulkIo {
  public:
    BulkIo(int out_fd, int in_fd, U2cBridge& bridge) : out_(out_fd), in_(in_fd), bridge_(bridge) {}
    void read_loop(const std::atomic<bool>& stop);
    void write_loop(const std::atomic<bool>& stop);
    uint64_t cancelled() const { return cancelled_.load(); }

  private:
    void cancel_stale(uint64_t gen);
    void send(const std::vector<std::vector<uint8_t>>& batch, uint64_t mine);
    int out_, in_;
    U2cBridge& bridge_;
    std::mutex mutex_;
    std::condition_variable cv_;
    std::vector<std::vector<uint8_t>> pending_;  // the newest batch's responses
    uint64_t gen_ = 0;                           // batches in
    std::atomic<uint64_t> taken_{0};             // the batch the writer is on
    std::atomic<uint64_t> cancelled_{0};
    pthread_t writer_{};
    std::atomic<bool> writer_started_{false};
};

void no_op(int) {}

void realtime(int priority) {
    const sched_param prio{priority};
    pthread_setschedparam(pthread_self(), SCHED_FIFO, &prio);
}

void BulkIo::cancel_stale(uint64_t gen) {
    for (int i = 0; i < 200 && writer_started_.load() && taken_.load() != gen; ++i) {
        pthread_kill(writer_, SIGUSR1);
        std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
}

void BulkIo::read_loop(const std::atomic<bool>& stop) {
    realtime(51);
    std::vector<uint8_t> buf(512);
    std::vector<std::vector<uint8_t>> responses;
    while (!stop.load()) {
        const ssize_t n = ::read(out_, buf.data(), buf.size());
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) {
            std::fprintf(stderr, "kt_i2c_gadget: bulk OUT: %s\n", std::strerror(errno));
            return;
        }
        bridge_.commands(buf.data(), static_cast<size_t>(n), responses);
        uint64_t gen;
        {
            std::lock_guard<std::mutex> lock(mutex_);
            pending_.swap(responses);
            gen = ++gen_;
        }
        cv_.notify_one();
        cancel_stale(gen);
    }
}

void BulkIo::write_loop(const std::atomic<bool>& stop) {
    realtime(50);
    writer_ = pthread_self();
    writer_started_.store(true);
    std::vector<std::vector<uint8_t>> batch;
    while (!stop.load()) {
        {
            std::unique_lock<std::mutex> lock(mutex_);
            cv_.wait_for(lock, std::chrono::milliseconds(100), [&] { return gen_ != taken_; });
            if (gen_ == taken_) continue;
            batch.swap(pending_);
            pending_.clear();
            taken_.store(gen_);
        }
        send(batch, taken_.load());
    }
}

// One batch's responses in order; a write interrupted while the batch is
// still the newest (a late cancel) is made again.
void BulkIo::send(const std::vector<std::vector<uint8_t>>& batch, uint64_t mine) {
    for (size_t i = 0; i < batch.size();) {
        const ssize_t w = ::write(in_, batch[i].data(), batch[i].size());
        const int err = errno;
        if (w >= 0) ++i;
        if (w < 0 && err != EINTR)
            std::fprintf(stderr, "kt_i2c_gadget: bulk IN: %s\n", std::strerror(err));
        std::lock_guard<std::mutex> lock(mutex_);
        if (gen_ != mine && i < batch.size()) {  // a new batch: the rest of this one is stale
            std::fprintf(stderr,
                         "kt_i2c_gadget: the host gave up on a batch: %zu of %zu "
                         "responses dropped (%llu times)\n",
                         batch.size() - i, batch.size(),
                         static_cast<unsigned long long>(cancelled_.fetch_add(1) + 1));
            return;
        }
        if (w < 0 && err != EINTR) ++i;
    }
}

// The endpoint files appear beside ep0 once the descriptors are written;
// dummy_udc's ep2out-bulk and ep1in-bulk take the U2C's addresses (dummy_hcd
// routes by the address in the descriptor).
int open_endpoint(const std::string& dir, const char* name, uint8_t address) {
    const std::string path = dir + "/" + name;
    const int fd = ::open(path.c_str(), O_RDWR);
    if (fd < 0)
        return std::fprintf(stderr, "kt_i2c_gadget: %s: %s\n", path.c_str(), std::strerror(errno)),
               -1;
    const std::vector<uint8_t> d = endpoint_config(address);
    if (::write(fd, d.data(), d.size()) != static_cast<ssize_t>(d.size())) {
        std::fprintf(stderr, "kt_i2c_gadget: configuring %s: %s\n", path.c_str(),
                     std::strerror(errno));
        ::close(fd);
        return -1;
    }
    return fd;
}

class Gadget {
  public:
    Gadget(std::string ep0, U2cBridge& bridge) : ep0_(std::move(ep0)), bridge_(bridge) {}
    ~Gadget();
    int run(const std::atomic<bool>& stop);

  private:
    void setup(int fd, const usb_ctrlrequest& c, const std::atomic<bool>& stop);
    bool start_io(const std::atomic<bool>& stop);
    std::string ep0_;
    U2cBridge& bridge_;
    int out_fd_ = -1, in_fd_ = -1;
    std::unique_ptr<BulkIo> bulk_;
    std::thread io_, writer_;
};

Gadget::~Gadget() {
    if (io_.joinable()) io_.detach();  // blocked in a read; the process is ending
    if (writer_.joinable()) writer_.detach();
}

bool Gadget::start_io(const std::atomic<bool>& stop) {
    if (out_fd_ >= 0) return true;
    const std::string dir = ep0_.substr(0, ep0_.rfind('/'));
    out_fd_ = open_endpoint(dir, "ep2out-bulk", kEpOut);
    in_fd_ = open_endpoint(dir, "ep1in-bulk", kEpIn);
    if (out_fd_ < 0 || in_fd_ < 0) return false;
    bulk_ = std::make_unique<BulkIo>(out_fd_, in_fd_, bridge_);
    writer_ = std::thread([this, &stop] { bulk_->write_loop(stop); });
    io_ = std::thread([this, &stop] { bulk_->read_loop(stop); });
    return true;
}

// gadgetfs answers the standard requests itself but SET_CONFIGURATION: the
// endpoints are enabled before it is acknowledged (a 0-byte read); anything
// else is stalled (a read on an IN request, a write on an OUT one).
void Gadget::setup(int fd, const usb_ctrlrequest& c, const std::atomic<bool>& stop) {
    uint8_t dummy = 0;
    const bool set_config = (c.bRequestType & USB_TYPE_MASK) == USB_TYPE_STANDARD &&
                            c.bRequest == USB_REQ_SET_CONFIGURATION;
    if (set_config && (c.wValue == 0 || start_io(stop))) {
        (void)!::read(fd, &dummy, 0);
        return;
    }
    std::fprintf(stderr, "kt_i2c_gadget: stalling request 0x%02x.%02x\n", c.bRequestType,
                 c.bRequest);
    if (c.bRequestType & USB_DIR_IN)
        (void)!::read(fd, &dummy, 0);
    else
        (void)!::write(fd, &dummy, 0);
}

int Gadget::run(const std::atomic<bool>& stop) {
    const int fd = ::open(ep0_.c_str(), O_RDWR);
    if (fd < 0)
        return std::fprintf(stderr, "kt_i2c_gadget: %s: %s\n", ep0_.c_str(), std::strerror(errno)),
               1;
    const std::vector<uint8_t> d = descriptors();
    if (::write(fd, d.data(), d.size()) != static_cast<ssize_t>(d.size()))
        return std::fprintf(stderr, "kt_i2c_gadget: writing the descriptors: %s\n",
                            std::strerror(errno)),
               1;
    while (!stop.load()) {
        usb_gadgetfs_event ev[5];
        const ssize_t n = ::read(fd, ev, sizeof ev);
        if (n < 0 && (errno == EINTR || errno == EL2HLT)) continue;  // EL2HLT: a stall done
        if (n < 0)
            return std::fprintf(stderr, "kt_i2c_gadget: ep0 read: %s\n", std::strerror(errno)), 1;
        for (size_t i = 0; i < static_cast<size_t>(n) / sizeof ev[0]; ++i)
            if (ev[i].type == GADGETFS_SETUP) setup(fd, ev[i].u.setup, stop);
    }
    return 0;
}

}  // namespace
}  // namespace suelo::kt

int main(int argc, char** argv) {
    if (argc != 2 && argc != 4) {
        std::fprintf(stderr, "usage: kt_i2c_gadget GADGETFS_EP0 [NAK_AFTER_S NAK_COUNT]\n");
        return 2;
    }
    // SIGUSR1 interrupts a pending bulk write (BulkIo): no SA_RESTART.
    struct sigaction sa {};
    sa.sa_handler = suelo::kt::no_op;
    sigaction(SIGUSR1, &sa, nullptr);
    suelo::kt::U2cBridge bridge(argc == 4 ? std::atof(argv[2]) : 0,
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
    suelo::kt::Gadget gadget(argv[1], bridge);
    const int rc = gadget.run(stop);
    stop.store(true);
    sampler.join();
    return rc;
}
