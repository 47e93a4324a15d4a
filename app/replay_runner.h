// `suelo replay`: the pipeline on a recorded dataset, as fast as possible on
// the inline scheduler and a replay clock (deterministic: same input, same
// output, bit for bit), or in real time on threads.
#pragma once

#include "app/map_runner.h"
#include "app/run_metrics.h"

#include <cstdio>
#include <string>
#include <vector>

#include "base/camera_model.h"
#include "firmware/config/config.h"

namespace suelo {

struct ReplayOptions {
    const char* command = "suelo replay";  // who replays: the prefix of every message
    std::string dataset;
    std::string trajectory;  // TUM output
    bool realtime = false;
    bool vision_only = false;
    double from_s = 0, until_s = 0;  // the part replayed (until 0: to the end)
    bool quiet = false;              // no progress lines
    bool list_problems = true;       // the dataset's bad rows on stderr (a sweep lists them once)
    std::string plot;                // SVG of the trajectory (and ground truth), if set
    MapOptions map;                  // the floor map, when any of its options is given
    const CameraGeometry* camera = nullptr;  // replaces sensor.yaml's (suelo calibrate)
};

// The frames skipped for one reason, by file, in dataset order.
struct SkippedFiles {
    std::string reason;
    std::vector<std::string> paths;
};

struct ReplaySummary {
    uint64_t frames_in_dataset = 0;
    uint64_t frames = 0;
    uint64_t skipped = 0;
    uint64_t invalid_motion = 0;
    uint64_t predicted = 0;  // poses from the motion model (a stall, a lost view)
    VoDegraded degraded;
    // The IMU went on this long after the camera's last frame (0: it did
    // not, by more than an outage): a trailing outage, not in the trajectory.
    double camera_ended_early_s = 0;
    uint64_t bad_rows = 0;
    uint64_t nonfinite_poses = 0;  // estimates with a NaN or inf, left out of the TUM file
    std::vector<SkippedFiles> skipped_files;  // per reason, first seen first
    uint64_t skipped_unnamed = 0;             // skips the pipeline could not itemize
    double wall_s = 0;
    double recording_s = 0;
    double fps = 0;             // thesis Eq. 6.2
    double realtime_ratio = 0;  // thesis Eq. 6.3, percent
    double decode_ms = 0;       // per frame
    double vo_ms = 0;           // per frame
    bool mapped = false;
    MapSummary map;
    // Thesis Eq. 6.1, the dataset taken for a closed circuit (replay_runner.cpp,
    // score_loop): against the ground truth's end when there is one, else
    // the estimate's end against its start.
    bool loop_from_truth = false;
    double distance_m = 0;  // driven: the ground truth's length, else the estimate's
    double end_gap_mm = 0;
    double loop_error_pct = 0;
};

// Returns 0 on success, 1 when the dataset or output cannot be used (the
// reason is printed to stderr).
int run_replay(const ReplayOptions& opt, const Config& cfg, ReplaySummary& summary);

void print_replay_summary(const ReplaySummary& s, FILE* out);

}  // namespace suelo
