// The gyro's integrated body angles over the recent past, to be read at any
// instant in it (a frame's exposure time): linear between stored entries,
// held at the ends. The newest entry is always the newest pushed, but it
// replaces the one before it while that is within kMinSpacing of the entry
// before, so the span kept is a time, not a sample count: an IMU at 10 kHz
// keeps as much of the past as one at 100 Hz (1024 entries at >= 1 ms: at
// least a second). Angles are integrals, so thinning them loses only the
// resolution of when a rotation happened, never the rotation.
// Fixed-size, no allocation; one writer and one reader on the same thread.
#pragma once

#include <array>

#include "base/time.h"

namespace suelo::fusion {

struct BodyAngles {
    double x = 0, y = 0, z = 0;  // rad, integrated rates about body x, y, z
};

class AngleHistory {
  public:
    static constexpr int kEntries = 1024;
    static constexpr TimeNs kMinSpacing = 1000000;  // 1 ms

    // Entries must come in time order (an older one is dropped: false).
    bool push(TimeNs t, const BodyAngles& a);
    bool empty() const { return count_ == 0; }
    void clear() { count_ = 0; }
    TimeNs newest_time() const;
    // False when empty.
    bool at(TimeNs t, BodyAngles& out) const;

  private:
    struct Entry {
        TimeNs t;
        BodyAngles a;
    };
    const Entry& back(int k) const { return hist_[(head_ + kEntries - 1 - k) % kEntries]; }

    std::array<Entry, kEntries> hist_{};
    int head_ = 0;
    int count_ = 0;
};

}  // namespace suelo::fusion
