// `suelo sim`: the unmodified firmware (Robot: pipeline, drive, telemetry,
// commands) against the simulated robot (hal/sim): the camera renders the
// floor from the true pose, the IMU chips are register-level emulators that
// the real drivers read, the motors are the L298N lines the firmware drives,
// and a route follower drives a circuit on the firmware's own estimate. On a
// simulated clock (as fast as the machine goes) or on the real one.
// At the end: the thesis's metrics against the simulator's truth.
#pragma once

#include "app/map_runner.h"
#include "app/run_metrics.h"

#include <cstdio>
#include <string>

#include "firmware/config/config.h"

namespace suelo {

struct SimOptions {
    std::string route = "rect";  // built-in name or waypoint file; "none": stand still
    bool realtime = false;
    std::string trajectory;      // estimate, TUM
    std::string truth;           // truth, TUM
    std::string plot;            // SVG of both
    std::string record;          // EuRoC/ASL recording of what the sensors gave
    bool stream_stdout = false;  // the text telemetry on stdout too
    double duration_s = 0;       // 0: until the route is done (with a time limit)
    bool quiet = false;
    int laps = 1;    // the route driven this many times over
    MapOptions map;  // the floor map, when any of its options is given
};

struct SimSummary {
    std::string route;
    bool completed = false;    // the run ended as asked (route driven, or --duration over)
    bool closed_loop = false;  // the route was driven to its end (Eq. 6.1 means a closed loop)
    bool interrupted = false;  // SIGINT/SIGTERM before the end
    double route_m = 0;        // the route's length
    double distance_m = 0;     // driven (truth)
    double sim_s = 0;          // simulated time
    double wall_s = 0;
    uint64_t frames = 0, skipped = 0, invalid_motion = 0, predicted = 0;
    VoDegraded degraded;
    double loop_error_pct = 0;  // thesis Eq. 6.1 (see print_sim_summary)
    double end_gap_mm = 0;      // |estimated end - true end|
    double true_gap_mm = 0;     // |true end - start|
    double ate_mm = 0;          // RMS position error over every pose
    double yaw_error_deg = 0;   // final
    double peak_speed_mps = 0;  // the fastest the robot went (truth, over 50 ms)...
    double peak_turn_dps = 0;   // ...and turned
    double fps = 0;             // thesis Eq. 6.2: frames per second of firmware time
    double realtime_ratio = 0;  // thesis Eq. 6.3: firmware time / simulated time, %
    double decode_ms = 0, vo_ms = 0;
    uint64_t recorded_frames = 0, record_drops = 0;
    // At every return to the start (each lap's end): the position error of
    // the odometry and, with a map, of the map-corrected pose, mm.
    std::vector<double> return_odometry_mm, return_map_mm;
    bool mapped = false;
    double map_ate_mm = 0;
    MapSummary map;
};

// 0, or 1 with the reason on stderr.
int run_sim(const SimOptions& opt, const Config& cfg, SimSummary& summary);
void print_sim_summary(const SimSummary& s, FILE* out);
void print_returns(const SimSummary& s, FILE* out);

}  // namespace suelo
