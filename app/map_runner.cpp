#include "app/map_runner.h"

#include "map/map_file.h"

namespace suelo {

map::FloorMapParams floor_map_params(const Config& cfg) {
    map::FloorMapParams p;
    p.max_keyframes = static_cast<size_t>(cfg.map.max_keyframes);
    p.node_spacing_m = 1e-3 * cfg.map.node_spacing_mm;
    p.keyframe_spacing_m = 1e-3 * cfg.map.keyframe_spacing_mm;
    p.closure_radius_m = 1e-3 * cfg.map.closure_radius_mm;
    p.recent_s = cfg.map.recent_s;
    p.match.min_zncc = cfg.map.min_zncc;
    p.match.min_distinctness = cfg.map.min_distinctness;
    return p;
}

std::unique_ptr<MapWorker> open_map(const MapOptions& opt, const Config& cfg,
                                    const PipelineParams& params, bool threaded, const char* who) {
    MapWorkerParams wp;
    wp.map = floor_map_params(cfg);
    wp.threaded = threaded;
    wp.start_known = cfg.map.start != "unknown";
    auto map = std::make_unique<MapWorker>(params.vo.camera, params.width, params.height, wp);
    std::string why;
    if (!map->ok(why)) {
        std::fprintf(stderr, "%s: floor map: %s\n", who, why.c_str());
        return nullptr;
    }
    if (!opt.in.empty() && map->load(opt.in, why) != 0) {
        std::fprintf(stderr, "%s: %s\n", who, why.c_str());
        return nullptr;
    }
    if (!opt.out.empty() && map::check_map_writable(opt.out, why) != 0) {
        std::fprintf(stderr, "%s: cannot save the floor map to %s: %s\n", who, opt.out.c_str(),
                     why.c_str());
        return nullptr;
    }
    if (opt.in.empty() && !wp.start_known)
        std::fprintf(stderr,
                     "%s: map.start = unknown but no --map to search: this run's map starts "
                     "at its own origin\n",
                     who);
    return map;
}

int close_map(MapWorker& map, const MapOptions& opt, const char* who) {
    map.stop();
    const map::MapStats& m = map.stats().map;
    if (m.searches > 0 && m.localized == 0)
        std::fprintf(stderr,
                     "%s: never found where it is in %s (%llu searches): no map pose was "
                     "published\n",
                     who, opt.in.c_str(), static_cast<unsigned long long>(m.searches));
    std::string why;
    if (!opt.out.empty() && map.save(opt.out, why) != 0) {
        std::fprintf(stderr, "%s: cannot save the floor map: %s\n", who, why.c_str());
        return 1;
    }
    return 0;
}

MapSummary map_summary(const MapWorker& map, const PipelineStats& st, double travelled_m,
                       double run_s) {
    MapSummary s;
    s.worker = map.stats();
    s.fed = st.map_fed;
    s.dropped = st.map_dropped;
    s.sample_ms = st.map_fed ? 1e-6 * static_cast<double>(st.map_ns) / st.map_fed : 0;
    s.travelled_m = travelled_m;
    s.run_s = run_s;
    return s;
}

void print_map_summary(const MapSummary& s, FILE* out) {
    const map::MapStats& m = s.worker.map;
    std::fprintf(out,
                 "map           %zu keyframes (%.1f MB, %.2f MB per metre driven; %llu on a "
                 "repeating floor, never matched), %zu nodes; "
                 "%llu floor samples (%llu dropped), %.3f ms each in the frame loop\n"
                 "closures      %llu attempted, %llu accepted, %llu refused (no match %llu, "
                 "the two keyframes disagreed %llu); the graph solved %llu times\n"
                 "map work      %.2f s (%.1f %% of the run; the thread's CPU time, or wall time "
                 "when in step)\n",
                 m.keyframes, 1e-6 * static_cast<double>(m.bytes),
                 s.travelled_m > 0 ? 1e-6 * static_cast<double>(m.bytes) / s.travelled_m : 0.0,
                 static_cast<unsigned long long>(m.repetitive), m.nodes,
                 static_cast<unsigned long long>(s.fed), static_cast<unsigned long long>(s.dropped),
                 s.sample_ms, static_cast<unsigned long long>(m.attempts),
                 static_cast<unsigned long long>(m.accepted),
                 static_cast<unsigned long long>(m.rejected_match + m.rejected_disagree),
                 static_cast<unsigned long long>(m.rejected_match),
                 static_cast<unsigned long long>(m.rejected_disagree),
                 static_cast<unsigned long long>(m.solves), s.worker.busy_s,
                 s.run_s > 0 ? 100.0 * s.worker.busy_s / s.run_s : 0.0);
    if (m.searches > 0) {
        char when[48] = "never";
        if (m.localized_after_ns >= 0)
            std::snprintf(when, sizeof when, "after %.2f s",
                          1e-9 * static_cast<double>(m.localized_after_ns));
        std::fprintf(out,
                     "relocalized   %s (unknown start): whole-map searches %llu (ambiguous %llu: "
                     "two places, or a floor repeating elsewhere), places found %llu, "
                     "confirmed %llu, refuted %llu\n",
                     when, static_cast<unsigned long long>(m.searches),
                     static_cast<unsigned long long>(m.ambiguous),
                     static_cast<unsigned long long>(m.found),
                     static_cast<unsigned long long>(m.localized),
                     static_cast<unsigned long long>(m.refuted));
    }
    if (m.budget_full > 0)
        std::fprintf(out, "map full      %llu keyframes not kept (map.max_keyframes)\n",
                     static_cast<unsigned long long>(m.budget_full));
}

}  // namespace suelo
