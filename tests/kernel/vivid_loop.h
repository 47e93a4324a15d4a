// vivid (the kernel's virtual video test driver) set up as a loop: frames
// written to its HDMI video output come back on its HDMI capture input
// (issue 26 records what that takes). The kernel test's helpers use it to
// feed a recorded dataset to the firmware's real V4L2 path.
//
// Frames carry an ID in their first 8 pixels (a counter and a magic), since
// capture and output run on separate kernel threads: a captured frame can
// repeat or skip an output frame, so sequence numbers alone cannot pair them.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

namespace suelo::kt {

constexpr int kWidth = 640;
constexpr int kHeight = 480;
constexpr size_t kFrameBytes = static_cast<size_t>(kWidth) * kHeight;

// Writes `id` into the frame's first 8 pixels; reads it back (false: no ID).
void stamp_id(uint8_t* grey, uint32_t id);
bool read_id(const uint8_t* grey, uint32_t& id);

// A V4L2 control of `fd` by its name ("Loop Video"); 0, or a negative errno
// (-ENOENT: no control of that name).
int set_control_by_name(int fd, const char* name, int value);

// The capture side: input 3 ("HDMI 0"), the loop's DV timings, loop video on,
// vivid's OSD text off. Opens `device`, sets, closes (vivid reconnects after
// a disconnect only once every handle is closed). 0 or a negative errno, the
// step in `error`; `rate` the frame rate of the timings set (90 Hz, or the
// fastest listed when the driver refuses the custom one).
int setup_capture(const std::string& device, double& rate, std::string& error);

// Writes frames to vivid's output at the DV timings' rate (90 Hz), each
// stamped with a counter: frame `n` is frames[n % size] with ID n. On a
// disconnect (ENODEV, POLLERR) it closes everything and reopens until it
// streams again or stop is set.
class LoopFeeder {
  public:
    LoopFeeder(std::string device, const std::vector<std::vector<uint8_t>>& frames);
    ~LoopFeeder();
    LoopFeeder(const LoopFeeder&) = delete;
    LoopFeeder& operator=(const LoopFeeder&) = delete;
    int open(std::string& error);  // 0 or a negative errno
    // Instead of the loop: frame 0 for the first `hold_first` frames out,
    // then each frame `repeat` times in order, then the last one for good
    // (the dataset driven once, for `suelo run`). Before run().
    void play_once(uint32_t hold_first, uint32_t repeat) {
        once_ = true;
        hold_first_ = hold_first;
        repeat_ = repeat > 0 ? repeat : 1;
    }
    void run(const std::atomic<bool>& stop);
    uint32_t written() const { return next_id_.load(); }
    uint32_t reopens() const { return reopens_.load(); }

  private:
    int map_and_queue(std::string& error);
    int queue(uint32_t index);
    int feed_one();
    size_t content(uint32_t id) const;
    void close();
    std::string device_;
    const std::vector<std::vector<uint8_t>>& frames_;
    int fd_ = -1;
    struct Buffer {
        void* addr = nullptr;
        size_t length = 0;
    };
    std::vector<Buffer> buffers_;
    std::atomic<uint32_t> next_id_{0};
    std::atomic<uint32_t> reopens_{0};
    bool once_ = false;
    uint32_t hold_first_ = 0, repeat_ = 1;
};

}  // namespace suelo::kt
