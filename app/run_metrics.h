// The thesis's run metrics, computed one way for `suelo replay` and
// `suelo sim`: Eq. 6.1 (closed-circuit error), Eq. 6.2 (frames per second of
// processing) and Eq. 6.3 (processing time over the time recorded or
// simulated), with the decode and VO time per frame.
#pragma once

#include <cstdio>

#include "firmware/pipeline/pipeline.h"

namespace suelo {

struct ThesisRates {
    double fps = 0;             // Eq. 6.2: frames handled (decoded or skipped) / processing_s
    double realtime_ratio = 0;  // Eq. 6.3: 100 x processing_s / covered_s
    double decode_ms = 0;       // per frame handled
    double vo_ms = 0;           // per frame through VO
};

// processing_s: the time the firmware spent on the frames (the whole run
// when it goes as fast as it can, or decode + VO); covered_s: the time the
// frames span (recorded or simulated).
ThesisRates thesis_rates(const PipelineStats& st, double processing_s, double covered_s);

// Eq. 6.1: 100 - 100 D / (D + gap), percent; D the distance driven, gap how
// far the estimated end lies from where the robot really ended (0 when
// nothing was driven).
double loop_error_pct(double distance_m, double gap_m);

// decode + VO time, s.
double frame_work_s(const PipelineStats& st);

// The frames whose estimate degraded, and why (the status line's vo=).
struct VoDegraded {
    uint64_t after_gap = 0, low_texture = 0, light_steps = 0;
    int masked_cells = 0;    // at the end
    int gyro_scale_ppm = 0;  // at the end
    // The accelerometer's check of vision's scale (fusion/scale_check.h), at the end.
    int scale_check_ppm = 0;
    bool scale_judged = false, scale_off = false;
    // Camera outages (PipelineStats: frames later than outage_frames intervals).
    uint64_t outages = 0, gyro_only_poses = 0;
    double longest_outage_s = 0, longest_outage_at_s = 0;
};
VoDegraded vo_degraded(const PipelineStats& st);
// "degraded      ...", "camera gaps   ...", "gyro scale    ..." and "scale check   ..." for the
// replay and sim summaries.
void print_vo_degraded(const VoDegraded& d, FILE* out);

}  // namespace suelo
