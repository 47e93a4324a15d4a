// The station's reader of the robot's stream (station/telemetry_reader.h):
// MAVLink 2 ODOMETRY / HEARTBEAT / STATUSTEXT and the text lines "P ..." and
// "S ...", from UDP datagrams or a serial byte stream. This is the only
// parser of the text line format (the firmware only writes it).
// Input: a flags byte, then records of a 1-byte time step (x 10 ms, so the
// 2 s MAVLink preference window opens and closes), a 2-byte little-endian
// length and the bytes: one datagram or one serial read each.
//   bit 0: serial instead of datagrams
//   bit 1: fix CRCs first (fuzz_support.h)
// Checks: poses go out in strictly increasing time, as many as poses()
// counts; a status is never the one before repeated.
#include <cmath>
#include <string>
#include <vector>

#include "station/telemetry_reader.h"
#include "tests/fuzz/fuzz_support.h"

using namespace suelo;

namespace {

class CheckingSink final : public station::TelemetryReader::Sink {
  public:
    void pose(const station::Pose& p) override {
        ++poses;
        // Found by this target (tests/fuzz/found/telemetry_reader/nan-time):
        // a NaN time passed the reader's ordering filter, and so did the
        // next pose whatever its time. The reader drops them now.
        FUZZ_CHECK(std::isfinite(p.t));
        FUZZ_CHECK(p.t > last_t_);
        last_t_ = p.t;
    }
    void status(const std::string& line) override {
        FUZZ_CHECK(!have_status_ || line != last_status_);
        have_status_ = true;
        last_status_ = line;
    }
    uint64_t poses = 0;

  private:
    double last_t_ = -HUGE_VAL;
    bool have_status_ = false;
    std::string last_status_;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    fuzz::Input in(data, size);
    const uint8_t flags = in.u8();
    CheckingSink sink;
    station::TelemetryReader reader(sink);
    hal::TimeNs now = 1'000'000'000;
    while (!in.empty()) {
        now += in.u8() * 10 * hal::kNsPerMs;
        size_t len = 0;
        const uint8_t* bytes = in.bytes(in.u16(), len);
        std::vector<uint8_t> d(bytes, bytes + len);
        if (flags & 2) fuzz::fix_frames(d.data(), d.size(), nullptr);
        if (flags & 1)
            reader.serial(d.data(), d.size(), now);
        else
            reader.datagram(d.data(), d.size(), now);
    }
    FUZZ_CHECK(sink.poses == reader.poses());
    return 0;
}
