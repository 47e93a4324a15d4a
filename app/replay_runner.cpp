#include "app/replay_runner.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>

#include "app/run_metrics.h"
#include "app/svg_plot.h"
#include "base/durable_file.h"
#include "dataset/euroc_dataset.h"
#include "dataset/replay_devices.h"
#include "firmware/pipeline/pipeline.h"
#include "firmware/robot/pipeline_config.h"
#include "hal/linux/clock_linux.h"

namespace suelo {
namespace {

class TumWriter final : public PoseSink {
  public:
    // map: the map-corrected poses' file, or null.
    TumWriter(FILE* f, std::vector<XY>* keep, FILE* map) : f_(f), keep_(keep), map_(map) {}
    void write(const fusion::PoseSample& p) override {
        if (p.flags & fusion::kPoseGyroOnly) return;  // the stream's alone: a frame's pose each
        if (map_) write_map_tum_line(map_, p);
        if (!write_tum_line(f_, p)) {
            ++nonfinite;
            return;
        }
        if (keep_) keep_->push_back(XY{p.x, p.y});
        if (written == 0) first_t = p.t;
        if (written > 0) path_m += std::hypot(p.x - last.x, p.y - last.y);
        last = p;
        ++written;
    }
    uint64_t written = 0;
    uint64_t nonfinite = 0;  // poses with a NaN or inf, not written
    hal::TimeNs first_t = 0;
    fusion::PoseSample last;  // the estimate's end
    double path_m = 0;        // the estimate's length

  private:
    FILE* f_;
    std::vector<XY>* keep_;
    FILE* map_;
};

// The map-corrected trajectory's file, when asked for; false (printed) when
// it cannot be written.
bool open_map_trajectory(const ReplayOptions& opt, DurableFile& f) {
    if (opt.map.trajectory.empty()) return true;
    std::string error;
    if (!f.open(opt.map.trajectory, error)) {
        std::fprintf(stderr, "%s: %s\n", opt.command, error.c_str());
        return false;
    }
    std::fprintf(f.stream(), "# suelo replay %s, map-corrected\n# t x y z qx qy qz qw\n",
                 opt.dataset.c_str());
    return true;
}

// The ground truth's length over the frames replayed (a --from/--until
// window keeps the whole truth).
double travelled_m(const hal::EurocDataset& ds) {
    double d = 0;
    const hal::TimeNs t0 = ds.frames.front().t, t1 = ds.frames.back().t;
    for (size_t i = 1; i < ds.groundtruth.size(); ++i)
        if (ds.groundtruth[i - 1].t >= t0 && ds.groundtruth[i].t <= t1)
            d += std::hypot(ds.groundtruth[i].x - ds.groundtruth[i - 1].x,
                            ds.groundtruth[i].y - ds.groundtruth[i - 1].y);
    return d;
}

// A gap in the recording longer than this (no frame and no IMU sample) is
// crossed in one step instead of stepping the loops through it.
constexpr hal::TimeNs kMaxGapNs = 10 * hal::kNsPerSec;

// Moves the replay clock to just before the next frame or IMU sample when
// that is more than kMaxGapNs away: the loops then skip the deadlines in
// between (counted as missed, phase kept), so a recording with an hour's
// (or a century's) pause takes no longer than one without.
void cross_gap(hal::ReplayClock& clock, const hal::EurocDataset& ds, size_t next_frame,
               size_t next_imu) {
    hal::TimeNs next = INT64_MAX;
    if (next_frame < ds.frames.size()) next = ds.frames[next_frame].t;
    if (next_imu < ds.imu.size() && ds.imu[next_imu].t < next) next = ds.imu[next_imu].t;
    if (next != INT64_MAX && next - clock.now() > kMaxGapNs)
        clock.sleep_until(next - hal::kNsPerSec);
}

// Which file each skipped frame was, and why: the pipeline's ring of
// undecodable frames (by sequence number = dataset index) and the replay
// camera's unreadable ones.
class SkipLog {
  public:
    void drain(Pipeline& p) {
        SkippedFrame sk;
        while (p.pop_skipped(sk))
            skips_.push_back({sk.sequence, sk.why});
    }
    void finish(const hal::ReplayCamera& camera, const hal::EurocDataset& ds, Pipeline& p,
                ReplaySummary& sum) {
        drain(p);
        for (size_t i = 0; i < ds.frames.size(); ++i)
            if (const int fault = camera.fault(i))
                skips_.push_back({i, hal::ReplayCamera::fault_name(fault)});
        std::sort(skips_.begin(), skips_.end(),  // each frame is skipped once at most
                  [](const Skip& a, const Skip& b) { return a.index < b.index; });
        for (const Skip& s : skips_) {
            auto g = std::find_if(sum.skipped_files.begin(), sum.skipped_files.end(),
                                  [&](const SkippedFiles& f) { return f.reason == s.why; });
            if (g == sum.skipped_files.end())
                g = sum.skipped_files.insert(g, SkippedFiles{s.why, {}});
            g->paths.push_back(s.index < ds.frames.size() ? ds.frames[s.index].path
                                                          : "frame " + std::to_string(s.index));
        }
        sum.skipped_unnamed = p.skipped_not_itemized();
    }

  private:
    struct Skip {
        size_t index;
        std::string why;
    };
    std::vector<Skip> skips_;
};

void print_problems(const hal::EurocDataset& ds, const char* command) {
    const size_t shown = ds.problems.size() < 20 ? ds.problems.size() : 20;
    for (size_t i = 0; i < shown; ++i)
        std::fprintf(stderr, "%s: %s\n", command, ds.problems[i].c_str());
    const uint64_t more = ds.problems.size() - shown + ds.problems_not_listed;
    if (more > 0)
        std::fprintf(stderr, "%s: ... and %llu more problems\n", command,
                     static_cast<unsigned long long>(more));
}

// The loops' phase: the IMU loop's deadlines fall on the recorded IMU
// times (a recording of suelo's own has them at its IMU loop's deadlines),
// so a sample is read when it was read live and a recording replays to the
// trajectory it was recorded with. The loader bounds every timestamp to
// 0..2^62 ns, so none of this can overflow.
hal::TimeNs loop_start(const hal::EurocDataset& ds, hal::TimeNs period) {
    hal::TimeNs start = ds.frames.front().t - 1;
    if (!ds.imu.empty()) {
        const hal::TimeNs imu0 = ds.imu.front().t;
        start = imu0 <= start ? imu0 : imu0 - ((imu0 - start + period - 1) / period) * period;
    }
    return start;
}

bool write_plot(const ReplayOptions& opt, const hal::EurocDataset& ds,
                const std::vector<XY>& track) {
    std::vector<Series> series;
    if (!ds.groundtruth.empty()) {
        Series gt{"ground truth", "#888888", {}};
        for (const auto& g : ds.groundtruth)
            gt.points.push_back(XY{g.x, g.y});
        series.push_back(gt);
    }
    series.push_back(Series{opt.vision_only ? "suelo (vision only)" : "suelo", "#d62728", track});
    if (write_trajectory_svg(opt.plot, opt.dataset, series)) return true;
    std::fprintf(stderr, "%s: %s: cannot write plot: %s\n", opt.command, opt.plot.c_str(),
                 std::strerror(errno));
    return false;
}

// The loops over the whole recording, with the progress by tenths.
struct ReplayRun {
    const ReplayOptions& opt;
    const hal::EurocDataset& ds;
    Pipeline& pipeline;
    hal::ReplayCamera& camera;
    SkipLog& skips;
    int last_decile = 0;

    void progress() {
        skips.drain(pipeline);
        const int decile = static_cast<int>(10 * camera.next_index() / ds.frames.size());
        if (!opt.quiet && decile > last_decile) {
            last_decile = decile;
            std::fprintf(stderr, "%s: %3d%% (%zu/%zu frames)\n", opt.command, decile * 10,
                         camera.next_index(), ds.frames.size());
        }
    }
    // On the inline scheduler and the replay clock, as fast as it goes.
    template <typename NextImu>
    void inline_until(Scheduler& sched, hal::ReplayClock& clock, hal::TimeNs end,
                      NextImu next_imu) {
        while (!pipeline.finished() && clock.now() <= end) {
            cross_gap(clock, ds, camera.next_index(), next_imu());
            sched.run_until(clock.now() + 100 * hal::kNsPerMs);
            progress();
        }
    }
    // On threads, paced by the recording. 0, or a negative errno (reported).
    int on_threads(Scheduler& sched, hal::Clock& wall, bool lock_memory) {
        if (const int r = sched.start(lock_memory); r < 0) {
            std::fprintf(stderr, "%s: cannot start the loops: %s\n", opt.command,
                         std::strerror(-r));
            return r;
        }
        while (!pipeline.finished()) {
            wall.sleep_until(wall.now() + 200 * hal::kNsPerMs);
            progress();
        }
        sched.stop();
        return 0;
    }
};

// The index of the ground-truth pose at time t: the last one not after it
// (the first when t is before them all).
size_t truth_index(const std::vector<hal::GroundTruthPose>& gt, hal::TimeNs t) {
    auto it =
        std::upper_bound(gt.begin(), gt.end(), t,
                         [](hal::TimeNs v, const hal::GroundTruthPose& g) { return v < g.t; });
    return it == gt.begin() ? 0 : static_cast<size_t>(it - gt.begin()) - 1;
}

// Thesis Eq. 6.1 on a closed circuit. With ground truth, D is its length
// over the estimate's time span and the gap is between the estimate's end
// and the truth's, the truth seen from its pose at the first estimate (the
// estimate's world is its start pose). Without, D is the estimate's length
// and the gap its end's distance from the start, as the thesis measured it.
void score_loop(const hal::EurocDataset& ds, const TumWriter& w, ReplaySummary& sum) {
    if (w.written == 0) return;
    double gap_m = std::hypot(w.last.x, w.last.y);
    sum.distance_m = w.path_m;
    sum.loop_from_truth = !ds.groundtruth.empty();
    if (sum.loop_from_truth) {
        const auto& gt = ds.groundtruth;
        const size_t i0 = truth_index(gt, w.first_t), i1 = truth_index(gt, w.last.t);
        const double c = std::cos(gt[i0].yaw), s = std::sin(gt[i0].yaw);
        const double dx = gt[i1].x - gt[i0].x, dy = gt[i1].y - gt[i0].y;
        gap_m = std::hypot(w.last.x - (c * dx + s * dy), w.last.y - (-s * dx + c * dy));
        sum.distance_m = 0;
        for (size_t i = i0; i < i1; ++i)
            sum.distance_m += std::hypot(gt[i + 1].x - gt[i].x, gt[i + 1].y - gt[i].y);
    }
    sum.end_gap_mm = 1e3 * gap_m;
    sum.loop_error_pct = loop_error_pct(sum.distance_m, gap_m);
}

void fill_summary(const ReplayOptions& opt, const hal::EurocDataset& ds, const PipelineStats& st,
                  double wall_s, ReplaySummary& sum) {
    sum.frames_in_dataset = ds.frames.size();
    sum.frames = st.frames;
    sum.skipped = st.skipped;
    sum.invalid_motion = st.invalid_motion;
    sum.predicted = st.predicted;
    sum.degraded = vo_degraded(st);
    if (!opt.vision_only && !ds.imu.empty()) {
        const hal::TimeNs after = ds.imu.back().t - ds.frames.back().t;
        if (after >=
            5 * hal::kNsPerSec / std::max(1.0, ds.rate_hz))  // PipelineParams::outage_frames
            sum.camera_ended_early_s = 1e-9 * static_cast<double>(after);
    }
    sum.bad_rows = ds.skipped_rows;
    sum.wall_s = wall_s;
    sum.recording_s = 1e-9 * static_cast<double>(ds.frames.back().t - ds.frames.front().t);
    // The processing time: as fast as possible, the whole run is processing;
    // in real time the loops wait for the data, so count the time spent
    // decoding and in VO instead.
    const ThesisRates r =
        thesis_rates(st, opt.realtime ? frame_work_s(st) : sum.wall_s, sum.recording_s);
    sum.fps = r.fps;
    sum.realtime_ratio = r.realtime_ratio;
    sum.decode_ms = r.decode_ms;
    sum.vo_ms = r.vo_ms;
}

}  // namespace

// The map around the run: made (and loaded) before, stopped, saved and
// summarized after. Inline unless the replay runs on threads.
struct ReplayMap {
    std::unique_ptr<MapWorker> worker;
    DurableFile trajectory;  // removed unless committed at close()
    bool open(const ReplayOptions& opt, const Config& cfg, const PipelineParams& params) {
        if (!opt.map.wanted()) return true;
        worker = open_map(opt.map, cfg, params, opt.realtime, opt.command);
        return worker && open_map_trajectory(opt, trajectory);
    }
    // 0, or 1 (printed).
    int close(const ReplayOptions& opt, const hal::EurocDataset& ds, const PipelineStats& st,
              ReplaySummary& sum) {
        if (!worker) return 0;
        int r = close_map(*worker, opt.map, opt.command);
        std::string error;
        if (trajectory.stream() && !trajectory.commit(error)) {
            std::fprintf(stderr, "%s: %s\n", opt.command, error.c_str());
            r = 1;
        }
        sum.mapped = true;
        sum.map = map_summary(*worker, st, travelled_m(ds), 0);
        return r;
    }
};

namespace {

// The recording, trimmed to --from/--until, its problems listed when asked
// for. False (printed) when it cannot be read.
bool load_recording(const ReplayOptions& opt, hal::EurocDataset& ds) {
    std::string error;
    if (!hal::load_euroc(opt.dataset, ds, error) ||
        ((opt.from_s > 0 || opt.until_s > 0) &&
         !hal::trim_euroc(ds, opt.from_s, opt.until_s, error))) {
        std::fprintf(stderr, "%s: %s\n", opt.command, error.c_str());
        return false;
    }
    if (opt.list_problems) print_problems(ds, opt.command);
    if (opt.camera) ds.camera = *opt.camera;  // suelo calibrate's replay with its result
    return true;
}

PipelineParams replay_params(const ReplayOptions& opt, const Config& cfg,
                             const hal::EurocDataset& ds) {
    PipelineParams params =
        pipeline_params(cfg, ds.camera, ds.width, ds.height, !opt.vision_only && !ds.imu.empty());
    if (ds.rate_hz > 0) set_frame_rate(params, ds.rate_hz);  // the recording's, not the config's
    return params;
}

// The clocks and the recording's devices: the loops on the replay clock,
// as fast as they go, or (--realtime) on the wall clock from the loops'
// start.
struct ReplayRig {
    hal::LinuxClock wall;
    hal::ReplayClock replay_clock;
    hal::OffsetClock real_clock;
    hal::Clock& clock;
    hal::ReplayCamera camera;
    hal::ReplayImu imu;

    ReplayRig(const ReplayOptions& opt, const hal::EurocDataset& ds, hal::TimeNs start)
        : replay_clock(start),
          real_clock(wall, start),
          clock(opt.realtime ? static_cast<hal::Clock&>(real_clock) : replay_clock),
          camera(ds, clock),
          imu(ds, clock) {}
};

// The odometry's TUM file: --trajectory's, or nowhere (/dev/null) when none
// is asked for (`suelo map`).
class OdometryFile {
  public:
    // The stream with its header written, or null (printed).
    FILE* open(const ReplayOptions& opt) {
        std::string error;
        if (opt.trajectory.empty()) discard_.reset(std::fopen("/dev/null", "w"));
        FILE* out = opt.trajectory.empty()              ? discard_.get()
                    : file_.open(opt.trajectory, error) ? file_.stream()
                                                        : nullptr;
        if (!out) {
            std::fprintf(stderr, "%s: %s\n", opt.command,
                         opt.trajectory.empty() ? "/dev/null: cannot write" : error.c_str());
            return nullptr;
        }
        std::fprintf(out, "# suelo replay %s\n# t x y z qx qy qz qw\n", opt.dataset.c_str());
        return out;
    }
    // False (printed) when the file cannot be made durable.
    bool commit(const ReplayOptions& opt) {
        std::string error;
        if (opt.trajectory.empty() || file_.commit(error)) return true;
        std::fprintf(stderr, "%s: %s\n", opt.command, error.c_str());
        return false;
    }

  private:
    DurableFile file_;  // removed unless committed
    FilePtr discard_;
};

// The pipeline's loops over the whole recording, the map's thread beside
// them, the pipeline flushed after. wall0: when the loops started. 0, or 1
// (printed).
int replay_loops(const ReplayOptions& opt, const Config& cfg, const hal::EurocDataset& ds,
                 const PipelineParams& params, ReplayRig& rig, Pipeline& pipeline, MapWorker* map,
                 SkipLog& skips, hal::TimeNs& wall0) {
    if (map) {
        pipeline.set_map(map);
        map->start();
    }
    Scheduler sched(rig.clock);
    pipeline.add_loops(sched);
    if (const int r = rig.camera.start(); r < 0) {
        std::fprintf(stderr, "%s: %s: %s\n", opt.command, opt.dataset.c_str(), std::strerror(-r));
        return 1;
    }
    wall0 = rig.wall.now();
    ReplayRun run{opt, ds, pipeline, rig.camera, skips};
    if (opt.realtime) {
        if (run.on_threads(sched, rig.wall, cfg.scheduler.lock_memory) < 0) return 1;
    } else {
        run.inline_until(sched, rig.replay_clock, ds.frames.back().t + hal::kNsPerSec,
                         [&] { return params.use_imu ? rig.imu.next_index() : ds.imu.size(); });
    }
    pipeline.flush();
    rig.camera.stop();
    return 0;
}

void summarize_replay(const ReplayOptions& opt, const hal::EurocDataset& ds,
                      const PipelineStats& st, const TumWriter& writer, double wall_s,
                      ReplaySummary& sum) {
    fill_summary(opt, ds, st, wall_s, sum);
    sum.nonfinite_poses = writer.nonfinite;
    sum.map.run_s = sum.wall_s;
    score_loop(ds, writer, sum);
    if (writer.nonfinite > 0)
        std::fprintf(stderr, "%s: %s: %llu poses with non-finite values not written\n", opt.command,
                     opt.trajectory.c_str(), static_cast<unsigned long long>(writer.nonfinite));
}

}  // namespace

int run_replay(const ReplayOptions& opt, const Config& cfg, ReplaySummary& sum) {
    hal::EurocDataset ds;
    if (!load_recording(opt, ds)) return 1;
    const PipelineParams params = replay_params(opt, cfg, ds);
    ReplayRig rig(opt, ds, loop_start(ds, params.loops.imu_period));
    std::vector<XY> track;
    if (!opt.plot.empty()) track.reserve(ds.frames.size());
    // The map first: a map that cannot be loaded leaves an existing
    // trajectory file as it was.
    ReplayMap map;
    if (!map.open(opt, cfg, params)) return 1;
    OdometryFile odometry;
    FILE* out = odometry.open(opt);
    if (!out) return 1;
    TumWriter writer(out, opt.plot.empty() ? nullptr : &track, map.trajectory.stream());
    Pipeline pipeline(params, rig.clock, rig.wall, rig.camera, &rig.imu, writer);
    SkipLog skips;
    hal::TimeNs wall0 = 0;
    if (replay_loops(opt, cfg, ds, params, rig, pipeline, map.worker.get(), skips, wall0) != 0)
        return 1;
    if (map.close(opt, ds, pipeline.stats(), sum) != 0) return 1;
    skips.finish(rig.camera, ds, pipeline, sum);
    if (!odometry.commit(opt)) return 1;
    if (!opt.plot.empty() && !write_plot(opt, ds, track)) return 1;
    summarize_replay(opt, ds, pipeline.stats(), writer,
                     1e-9 * static_cast<double>(rig.wall.now() - wall0), sum);
    return 0;
}

// Up to kShownReasons reasons with up to kShownFiles files each, and counts
// of the rest: enough to find and fix them, short enough to read.
void print_skipped_files(const ReplaySummary& s, FILE* out) {
    constexpr size_t kShownReasons = 10, kShownFiles = 10;
    size_t rest_frames = 0;
    for (size_t g = 0; g < s.skipped_files.size(); ++g) {
        const SkippedFiles& f = s.skipped_files[g];
        if (g >= kShownReasons) {
            rest_frames += f.paths.size();
            continue;
        }
        std::fprintf(out, "skipped       %zu frame%s: %s\n", f.paths.size(),
                     f.paths.size() == 1 ? "" : "s", f.reason.c_str());
        for (size_t i = 0; i < f.paths.size() && i < kShownFiles; ++i)
            std::fprintf(out, "                %s\n", f.paths[i].c_str());
        if (f.paths.size() > kShownFiles)
            std::fprintf(out, "                ... and %zu more\n", f.paths.size() - kShownFiles);
    }
    if (rest_frames > 0)
        std::fprintf(out, "skipped       %zu more frames for %zu other reasons\n", rest_frames,
                     s.skipped_files.size() - kShownReasons);
    if (s.skipped_unnamed > 0)
        std::fprintf(out, "skipped       %llu more frames not itemized\n",
                     static_cast<unsigned long long>(s.skipped_unnamed));
}

void print_replay_summary(const ReplaySummary& s, FILE* out) {
    std::fprintf(out,
                 "frames        %llu of %llu (skipped %llu, no motion %llu, predicted %llu, bad "
                 "index rows %llu)\n"
                 "time          %.2f s for %.2f s of recording\n"
                 "frames/s      %.1f (thesis Eq. 6.2)\n"
                 "realtime      %.2f %% (thesis Eq. 6.3: processing / recording time)\n"
                 "ms/frame      decode %.3f, vo %.3f\n",
                 static_cast<unsigned long long>(s.frames),
                 static_cast<unsigned long long>(s.frames_in_dataset),
                 static_cast<unsigned long long>(s.skipped),
                 static_cast<unsigned long long>(s.invalid_motion),
                 static_cast<unsigned long long>(s.predicted),
                 static_cast<unsigned long long>(s.bad_rows), s.wall_s, s.recording_s, s.fps,
                 s.realtime_ratio, s.decode_ms, s.vo_ms);
    if (s.loop_from_truth)
        std::fprintf(out,
                     "loop error    %.3f %% (thesis Eq. 6.1: %.3f m driven (ground truth), "
                     "estimated vs true end %.2f mm)\n",
                     s.loop_error_pct, s.distance_m, s.end_gap_mm);
    else
        std::fprintf(out,
                     "loop error    %.3f %% (thesis Eq. 6.1 as the thesis measured it: no ground "
                     "truth, a closed circuit assumed; the estimate's end %.2f mm from its start "
                     "after %.3f m)\n",
                     s.loop_error_pct, s.end_gap_mm, s.distance_m);
    print_vo_degraded(s.degraded, out);
    if (s.camera_ended_early_s > 0)
        std::fprintf(out,
                     "camera end    the last frame came %.2f s before the IMU's last sample: "
                     "that time (an outage at the end) is not in the trajectory\n",
                     s.camera_ended_early_s);
    if (s.mapped) print_map_summary(s.map, out);
    print_skipped_files(s, out);
}

}  // namespace suelo
