#include "app/run_metrics.h"

namespace suelo {

double frame_work_s(const PipelineStats& st) {
    return 1e-9 * static_cast<double>(st.decode_ns + st.vo_ns);
}

double loop_error_pct(double distance_m, double gap_m) {
    return distance_m > 0 ? 100.0 - 100.0 * distance_m / (distance_m + gap_m) : 0;
}

ThesisRates thesis_rates(const PipelineStats& st, double processing_s, double covered_s) {
    ThesisRates r;
    const double handled = static_cast<double>(st.frames + st.skipped);
    r.fps = processing_s > 0 ? handled / processing_s : 0;
    r.realtime_ratio = covered_s > 0 ? 100.0 * processing_s / covered_s : 0;
    r.decode_ms = 1e-6 * static_cast<double>(st.decode_ns) / (handled > 0 ? handled : 1);
    r.vo_ms = st.frames ? 1e-6 * static_cast<double>(st.vo_ns) / static_cast<double>(st.frames) : 0;
    return r;
}

VoDegraded vo_degraded(const PipelineStats& st) {
    VoDegraded d{st.after_gap, st.low_texture, st.light_steps, st.masked_cells, st.gyro_scale_ppm};
    d.scale_check_ppm = st.scale_check_ppm;
    d.scale_judged = st.scale_judged;
    d.scale_off = st.scale_off;
    d.outages = st.outages;
    d.gyro_only_poses = st.gyro_only_poses;
    d.longest_outage_s = st.longest_outage_s;
    d.longest_outage_at_s = st.longest_outage_at_s;
    return d;
}

void print_vo_degraded(const VoDegraded& d, FILE* out) {
    std::fprintf(out,
                 "degraded      %llu frames measured across a stall, %llu on low texture, %llu "
                 "across a light step; %d image cells masked (an image-fixed pattern)\n",
                 static_cast<unsigned long long>(d.after_gap),
                 static_cast<unsigned long long>(d.low_texture),
                 static_cast<unsigned long long>(d.light_steps), d.masked_cells);
    if (d.outages == 0)
        std::fprintf(out, "camera gaps   none\n");
    else
        std::fprintf(out,
                     "camera gaps   %llu, the longest %.2f s from %.2f s: heading from the gyro "
                     "alone across them, position held (%llu gyro-only poses streamed)\n",
                     static_cast<unsigned long long>(d.outages), d.longest_outage_s,
                     d.longest_outage_at_s, static_cast<unsigned long long>(d.gyro_only_poses));
    std::fprintf(out, "gyro scale    %+.2f %% of its reading (learned against vision)\n",
                 1e-4 * d.gyro_scale_ppm);
    if (!d.scale_judged)
        std::fprintf(out, "scale check   not judged (too little speeding up and slowing down)\n");
    else
        std::fprintf(out, "scale check   vision %+.1f %% against the accelerometer%s\n",
                     1e-4 * d.scale_check_ppm,
                     d.scale_off ? ": OFF, camera.height_above_floor_m looks wrong" : "");
}

}  // namespace suelo
