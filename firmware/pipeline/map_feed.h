// What the frame loop hands the floor map (map/floor_map.h), and what it
// gets back. Every node_spacing of travel the frame loop samples the floor
// under the frame (map::FloorSampler, a fraction of a millisecond) and gives
// it to the MapSink with the odometry pose; the sink (firmware/mapping) runs
// the map off the real-time path, on its own low-priority thread, and hands
// back the newest correction: map pose = map_from_odom * odometry pose.
// Both calls return at once: a full queue drops the frame (counted).
#pragma once

#include <cstdint>

#include "base/se2.h"

namespace suelo {

constexpr int kMapMaxCells = 128;

struct MapFrame {
    int64_t t_ns = 0;
    Se2 odom;
    int cells = 0;
    uint8_t pixels[kMapMaxCells * kMapMaxCells];
};

struct MapCorrection {
    Se2 map_from_odom;
    uint32_t closures = 0;   // accepted so far
    uint8_t resets = 0;      // counts corrections that moved the map pose (ODOMETRY reset_counter)
    bool localized = false;  // false until the first closure (a loaded map, unknown start)
};

class MapSink {
  public:
    virtual ~MapSink() = default;
    // The frame loop: one floor sample. False when it was dropped.
    virtual bool floor(const MapFrame& f) = 0;
    // The frame loop: the newest correction, when there is one since the last call.
    virtual bool correction(MapCorrection& out) = 0;
};

}  // namespace suelo
