// Replay backends: a Camera and an ImuSource that hand out a recorded
// dataset's frames and samples once the clock has reached their timestamps.
// With the inline scheduler on a replay clock this runs as fast as the
// machine can; with threads on a real clock offset to the dataset's start
// it runs in real time.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "base/input_file.h"
#include "dataset/euroc_dataset.h"
#include "hal/camera.h"
#include "hal/clock.h"
#include "hal/imu_source.h"

namespace suelo::hal {

class ReplayCamera final : public Camera {
  public:
    // The frame bound of every outside file (base/input_file.h).
    static constexpr size_t kMaxFrameBytes = input_limits(InputKind::kFrame).max_bytes;

    ReplayCamera(const EurocDataset& ds, Clock& clock);
    int start() override;
    int stop() override;
    // -EAGAIN until the next frame is due (waiting up to `timeout` on the
    // clock), -ENODATA after the last one, -EIO when a frame file cannot be
    // read: missing, unreadable, not a regular file (a FIFO would block),
    // larger than kMaxFrameBytes (the frame is consumed, so the caller skips
    // and counts it; fault() says why).
    int dequeue(Frame& out, TimeNs timeout) override;
    int requeue(const Frame& frame) override;
    size_t next_index() const { return next_; }
    const char* last_error() const override { return error_; }

    // Why frame `index` of the dataset could not be read (0: it was read,
    // or not yet); fault_name() turns it into words. Preallocated, one per
    // frame, so the frame path stays free of allocation.
    static constexpr int kNotRegular = -100000, kTooBig = -100001;
    int fault(size_t index) const { return index < faults_.size() ? faults_[index] : 0; }
    uint64_t faulty() const { return faulty_; }
    static const char* fault_name(int fault);

  private:
    int read_frame(const std::string& path, size_t& len);

    const EurocDataset& ds_;
    Clock& clock_;
    std::vector<uint8_t> buffer_;
    std::vector<int> faults_;
    uint64_t faulty_ = 0;
    size_t next_ = 0;
    bool started_ = false;
    bool lent_ = false;
    char error_[300] = "";
};

class ReplayImu final : public ImuSource {
  public:
    ReplayImu(const EurocDataset& ds, const Clock& clock) : ds_(ds), clock_(clock) {}
    int poll(ImuSample& out) override;
    int poll_mag(MagSample& out) override;
    bool done() const { return next_ >= ds_.imu.size(); }
    size_t next_index() const { return next_; }

  private:
    const EurocDataset& ds_;
    const Clock& clock_;
    size_t next_ = 0;
    size_t next_mag_ = 0;
};

// A clock for replays: time moves only when someone sleeps, straight to the
// deadline.
class ReplayClock final : public Clock {
  public:
    explicit ReplayClock(TimeNs start) : now_(start) {}
    TimeNs now() const override { return now_; }
    void sleep_until(TimeNs deadline) override {
        if (deadline > now_) now_ = deadline;
    }

  private:
    TimeNs now_;
};

// The real monotonic clock shifted so that it reads `start` now.
class OffsetClock final : public Clock {
  public:
    OffsetClock(Clock& base, TimeNs start) : base_(base), offset_(start - base.now()) {}
    TimeNs now() const override { return base_.now() + offset_; }
    void sleep_until(TimeNs deadline) override { base_.sleep_until(deadline - offset_); }

  private:
    Clock& base_;
    TimeNs offset_;
};

}  // namespace suelo::hal
