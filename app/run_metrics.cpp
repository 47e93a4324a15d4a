#include "app/run_metrics.h"

namespace suelo {

double frame_work_s(const PipelineStats& st) {
    return 1e-9 * static_cast<double>(st.decode_ns + st.vo_ns);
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
    return VoDegraded{st.after_gap, st.low_texture, st.light_steps, st.masked_cells,
                      st.gyro_scale_ppm};
}

void print_vo_degraded(const VoDegraded& d, FILE* out) {
    std::fprintf(out,
                 "degraded      %llu frames measured across a stall, %llu on low texture, %llu "
                 "across a light step; %d image cells masked (an image-fixed pattern)\n",
                 static_cast<unsigned long long>(d.after_gap),
                 static_cast<unsigned long long>(d.low_texture),
                 static_cast<unsigned long long>(d.light_steps), d.masked_cells);
    std::fprintf(out, "gyro scale    %+.2f %% of its reading (learned against vision)\n",
                 1e-4 * d.gyro_scale_ppm);
}

}  // namespace suelo
