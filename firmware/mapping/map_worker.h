// The floor map's runner (map/floor_map.h) behind the pipeline's MapSink:
// threaded on the robot (a low-priority thread fed by an SPSC ring, so the
// frame loop never waits on the map: a full ring drops the floor sample,
// counted), or inline for the replay and the simulator, where the map then
// runs in step with the frames and a run is reproducible to the bit.
// Loads a saved map (its keyframes fixed: the robot localizes in it) and
// saves the map at the end.
#pragma once

#include <atomic>
#include <string>
#include <thread>

#include "base/ring.h"
#include "firmware/pipeline/map_feed.h"
#include "map/floor_map.h"
#include "map/map_file.h"

namespace suelo {

struct MapWorkerParams {
    map::FloorMapParams map;
    bool threaded = true;
    bool start_known = true;  // with a saved map: at its origin, else to be found
    // A correction that moves the map pose more than this counts as a reset
    // (ODOMETRY's reset_counter of the map estimate).
    double reset_m = 1e-4, reset_deg = 0.05;
};

struct MapWorkerStats {
    map::MapStats map;
    uint64_t frames_seen = 0;  // floor samples processed
    double busy_s = 0;         // thread CPU time spent on them
};

class MapWorker final : public MapSink {
  public:
    MapWorker(const CameraGeometry& cam, int width, int height, const MapWorkerParams& p);
    ~MapWorker() override;
    MapWorker(const MapWorker&) = delete;
    MapWorker& operator=(const MapWorker&) = delete;

    // Start-up: the camera sees enough floor for a grid (else why not).
    bool ok(std::string& why) const;
    // Start-up: a saved map to localize in (0, or -1 with the reason). The
    // robot starts where the map's origin is (its first run's start), or,
    // start_known false, somewhere on it: the map pose waits until found.
    int load(const std::string& path, std::string& error);
    void start();  // publishes the starting state; threaded: starts the thread
    void stop();   // drains what is queued and joins
    // After stop(): the map with its optimized poses.
    int save(const std::string& path, std::string& error) const;
    MapWorkerStats stats() const;  // after stop()

    bool floor(const MapFrame& f) override;
    bool correction(MapCorrection& out) override;

  private:
    void process(const MapFrame& f);
    void run();

    MapWorkerParams p_;
    map::FloorSampler sampler_;
    map::FloorMap map_;
    map::FloorImage scratch_;
    SpscRing<MapFrame, 8> in_;
    MapFrame thread_frame_;  // the thread's, popped into
    SpscRing<MapCorrection, 8> out_;
    MapCorrection latest_;  // the worker's side
    uint64_t frames_seen_ = 0;
    double busy_s_ = 0;
    std::thread thread_;
    std::atomic<bool> running_{false};
};

}  // namespace suelo
