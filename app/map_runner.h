// The floor map around a run (`suelo replay`, `suelo sim`, `suelo map`):
// the MapWorker made from the configuration, an optional saved map loaded,
// the map trajectory written, the map saved at the end, and its summary.
#pragma once

#include <cstdio>
#include <memory>
#include <string>

#include "firmware/config/config.h"
#include "firmware/mapping/map_worker.h"
#include "firmware/pipeline/pipeline.h"

namespace suelo {

struct MapOptions {
    std::string in;          // --map: a saved map to localize in
    std::string out;         // --map-out: where to save the map
    std::string trajectory;  // --map-trajectory: TUM of the map-corrected poses
    bool wanted() const { return !in.empty() || !out.empty() || !trajectory.empty(); }
};

map::FloorMapParams floor_map_params(const Config& cfg);

// Null (the reason printed, prefixed by `who`) when the map cannot be made
// or loaded. threaded: on its own thread (the robot, a real-time replay),
// else in step with the frames (reproducible).
std::unique_ptr<MapWorker> open_map(const MapOptions& opt, const Config& cfg,
                                    const PipelineParams& params, bool threaded, const char* who);
// Stops the worker and saves the map if asked. 0, or 1 (printed).
int close_map(MapWorker& map, const MapOptions& opt, const char* who);

struct MapSummary {
    MapWorkerStats worker;
    uint64_t fed = 0, dropped = 0;  // floor samples the frame loop gave / the queue dropped
    double sample_ms = 0;           // frame loop: per floor sample
    double run_s = 0;               // the run's wall time (the thread's share)
    double travelled_m = 0;
};
// After close_map(): the worker's and the frame loop's numbers.
MapSummary map_summary(const MapWorker& map, const PipelineStats& st, double travelled_m,
                       double run_s);
void print_map_summary(const MapSummary& s, FILE* out);

}  // namespace suelo
