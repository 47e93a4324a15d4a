#include "app/laptop/mosaic_runner.h"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <vector>

#include "app/laptop/png_writer.h"
#include "app/replay_runner.h"
#include "base/durable_file.h"
#include "base/input_file.h"
#include "dataset/euroc_dataset.h"
#include "dataset/tum_file.h"
#include "drivers/image_file.h"
#include "drivers/mjpeg_decoder.h"
#include "drivers/png_decoder.h"
#include "hal/linux/clock_linux.h"
#include "mosaic/floor_mosaic.h"
#include "mosaic/pose_track.h"
#include "vo/flat_field.h"

namespace suelo {
namespace {

using mosaic::RobotPose;
using mosaic::StampedPose;

// A frame further than this from the trajectory's nearest poses on either
// side has no pose to be stitched by.
constexpr hal::TimeNs kMaxPoseGapNs = hal::kNsPerSec / 2;
// The trajectories' colours: the one stitched by, and the ground truth.
constexpr mosaic::Rgb kTrackColour{214, 39, 40};
constexpr mosaic::Rgb kTruthColour{31, 119, 180};
constexpr mosaic::Rgb kBackground{236, 236, 232};

std::vector<StampedPose> to_track(const std::vector<hal::TumPose>& tum) {
    std::vector<StampedPose> track;
    track.reserve(tum.size());
    for (const hal::TumPose& p : tum)
        track.push_back(StampedPose{p.t, RobotPose{p.x, p.y, p.yaw, p.roll, p.pitch}});
    return track;
}

// suelo's own poses: the replay, as `suelo replay` runs it, into a
// temporary TUM file read back like any other.
bool replay_poses(const MosaicOptions& opt, const Config& cfg, std::vector<hal::TumPose>& tum) {
    const char* dir = std::getenv("TMPDIR");
    std::string path = std::string(dir && *dir ? dir : "/tmp") + "/suelo-mosaic-XXXXXX.tum";
    const int fd = mkstemps(path.data(), 4);
    if (fd < 0) {
        std::fprintf(stderr, "suelo mosaic: %s: %s\n", path.c_str(), std::strerror(errno));
        return false;
    }
    close(fd);
    if (!opt.quiet)
        std::fprintf(stderr, "suelo mosaic: replaying %s for its poses\n", opt.dataset.c_str());
    ReplayOptions ro;
    ro.command = "suelo mosaic";
    ro.dataset = opt.dataset;
    ro.trajectory = path;
    ro.quiet = opt.quiet;
    ReplaySummary rs;
    std::string error;
    const bool ok = run_replay(ro, cfg, rs) == 0 && hal::read_tum(path, tum, error);
    if (!error.empty()) std::fprintf(stderr, "suelo mosaic: %s\n", error.c_str());
    std::remove(path.c_str());
    return ok;
}

bool load_poses(const MosaicOptions& opt, const Config& cfg, std::vector<StampedPose>& track,
                MosaicSummary& sum) {
    std::vector<hal::TumPose> tum;
    sum.poses_from = opt.trajectory.empty() ? "suelo replay" : opt.trajectory;
    if (opt.trajectory.empty()) {
        if (!replay_poses(opt, cfg, tum)) return false;
    } else {
        std::string error;
        if (!hal::read_tum(opt.trajectory, tum, error)) {
            std::fprintf(stderr, "suelo mosaic: --trajectory %s\n", error.c_str());
            return false;
        }
    }
    if (tum.empty()) {
        std::fprintf(stderr, "suelo mosaic: %s: the trajectory has no poses\n",
                     sum.poses_from.c_str());
        return false;
    }
    track = to_track(tum);
    return true;
}

// The frames to stitch (every step-th one the trajectory covers) and their poses.
struct Plan {
    std::vector<size_t> frames;
    std::vector<RobotPose> poses;
};

bool plan_frames(const MosaicOptions& opt, const hal::EurocDataset& ds,
                 const std::vector<StampedPose>& track, Plan& plan, MosaicSummary& sum) {
    for (size_t k = 0; k < ds.frames.size(); k += static_cast<size_t>(opt.step)) {
        RobotPose p;
        if (!mosaic::pose_at(track, ds.frames[k].t, kMaxPoseGapNs, p)) {
            ++sum.no_pose;
            continue;
        }
        plan.frames.push_back(k);
        plan.poses.push_back(p);
    }
    if (plan.frames.empty()) {
        std::fprintf(stderr,
                     "suelo mosaic: %s covers %.3f..%.3f s, the frames are at %.3f..%.3f s: no "
                     "frame has a pose\n",
                     sum.poses_from.c_str(), 1e-9 * track.front().t_ns, 1e-9 * track.back().t_ns,
                     1e-9 * ds.frames.front().t, 1e-9 * ds.frames.back().t);
        return false;
    }
    if (sum.no_pose > 0)
        std::fprintf(stderr, "suelo mosaic: %zu frames left out: %s has no pose for them\n",
                     sum.no_pose, sum.poses_from.c_str());
    return true;
}

bool fits(const mosaic::MosaicGrid& g) {
    return g.width <= kMosaicMaxSide && g.height <= kMosaicMaxSide &&
           static_cast<double>(g.width) * g.height <= kMosaicMaxPixels;
}

// At --mm-per-px, or the camera's own ground resolution made coarser (in
// steps of 10 %) until the mosaic fits. False (reported) when the one asked
// for does not.
bool choose_grid(const MosaicOptions& opt, const hal::EurocDataset& ds, const Plan& plan,
                 mosaic::MosaicGrid& grid, const MosaicSummary& sum) {
    mosaic::FloorBox box;
    for (const RobotPose& p : plan.poses)
        box.add(mosaic::frame_footprint(ds.camera, ds.width, ds.height, p));
    const double span_x = box.max_x - box.min_x, span_y = box.max_y - box.min_y;
    if (!(span_x <= kMosaicMaxExtentM && span_y <= kMosaicMaxExtentM)) {
        std::fprintf(stderr,
                     "suelo mosaic: %s: the frames' poses span %.4g x %.4g m, more than a mosaic "
                     "covers (%.0f m each way): a pose far off the floor?\n",
                     sum.poses_from.c_str(), span_x, span_y, kMosaicMaxExtentM);
        return false;
    }
    double m_per_px = opt.mm_per_px > 0 ? 1e-3 * opt.mm_per_px : ds.camera.metres_per_pixel();
    grid = mosaic::grid_covering(box, m_per_px);
    while (opt.mm_per_px <= 0 && !fits(grid)) {
        m_per_px *= 1.1;
        grid = mosaic::grid_covering(box, m_per_px);
    }
    if (fits(grid)) return true;
    const double side_m = std::max(box.max_x - box.min_x, box.max_y - box.min_y);
    const double area = (box.max_x - box.min_x) * (box.max_y - box.min_y);
    // The finest that fits, with 1 % for the margins, rounded up as printed.
    const double least = std::ceil(1.01e6 * std::max(side_m / (kMosaicMaxSide - 2),
                                                     std::sqrt(area / kMosaicMaxPixels))) /
                         1000;
    std::fprintf(stderr,
                 "suelo mosaic: at %g mm/px the mosaic of %.0f x %.0f mm would be %d x %d px, "
                 "more than %d a side or %.0f M pixels: use --mm-per-px %.3f or more\n",
                 opt.mm_per_px, 1e3 * (box.max_y - box.min_y), 1e3 * (box.max_x - box.min_x),
                 grid.width, grid.height, kMosaicMaxSide, kMosaicMaxPixels / 1e6, least);
    return false;
}

// A frame file, JPEG or PNG, to grey.
class FrameReader {
  public:
    FrameReader(const hal::EurocDataset& ds, const Config& cfg)
        : jpeg_(ds.width, ds.height, cfg.camera.jpeg_fast_idct), png_(ds.width, ds.height) {}
    // False with the reason in error().
    bool read(const std::string& path, uint8_t* grey) {
        std::string why;
        if (!read_input_file(path, InputKind::kFrame, bytes_, why)) {
            error_ = why;
            return false;
        }
        const uint8_t* data = reinterpret_cast<const uint8_t*>(bytes_.data());
        const bool png =
            drivers::image_file_kind(data, bytes_.size()) == drivers::ImageFileKind::kPng;
        const int r =
            png ? png_.decode(data, bytes_.size(), grey) : jpeg_.decode(data, bytes_.size(), grey);
        if (r == 0) return true;
        error_ = path + ": " + (png ? png_.last_error() : jpeg_.last_error());
        return false;
    }
    const std::string& error() const { return error_; }

  private:
    drivers::MjpegDecoder jpeg_;
    drivers::PngDecoder png_;
    std::string bytes_;
    std::string error_;
};

std::vector<float> flat_gains(const hal::EurocDataset& ds, const Config& cfg) {
    const vo::FlatField flat(ds.camera, ds.width, ds.height, cfg.camera.vignetting_exponent);
    std::vector<float> gain;
    if (!flat.enabled()) return gain;
    gain.resize(static_cast<size_t>(ds.width) * ds.height);
    for (int y = 0; y < ds.height; ++y)
        for (int x = 0; x < ds.width; ++x)
            gain[static_cast<size_t>(y) * ds.width + x] = flat.gain_at(x, y) / 256.0f;
    return gain;
}

// The residual, averaged over the frames weighted by their overlap.
struct FitTally {
    double residual_sum = 0;
    double overlap = 0;
    void add(const mosaic::FrameFit& fit, size_t frame, MosaicSummary& sum) {
        if (fit.overlap == 0) return;
        residual_sum += fit.residual * static_cast<double>(fit.overlap);
        overlap += static_cast<double>(fit.overlap);
        if (fit.residual > sum.worst_residual) {
            sum.worst_residual = fit.residual;
            sum.worst_frame = frame;
        }
    }
};

void stitch(const MosaicOptions& opt, const hal::EurocDataset& ds, const Config& cfg,
            const Plan& plan, mosaic::FloorMosaic& m, MosaicSummary& sum) {
    FrameReader reader(ds, cfg);
    std::vector<uint8_t> grey(static_cast<size_t>(ds.width) * ds.height);
    FitTally tally;
    int last_decile = 0;
    for (size_t i = 0; i < plan.frames.size(); ++i) {
        if (!reader.read(ds.frames[plan.frames[i]].path, grey.data())) {
            if (sum.unreadable++ < 5)
                std::fprintf(stderr, "suelo mosaic: left out %s\n", reader.error().c_str());
            continue;
        }
        const mosaic::FrameFit fit = m.add(grey.data(), plan.poses[i]);
        tally.add(fit, plan.frames[i], sum);
        sum.gain_min = std::min(sum.gain_min, fit.gain);
        sum.gain_max = std::max(sum.gain_max, fit.gain);
        ++sum.frames_used;
        const int decile = static_cast<int>(10 * (i + 1) / plan.frames.size());
        if (!opt.quiet && decile > last_decile) {
            last_decile = decile;
            std::fprintf(stderr, "suelo mosaic: %3d%% (%zu/%zu frames)\n", decile * 10, i + 1,
                         plan.frames.size());
        }
    }
    sum.residual = tally.overlap > 0 ? tally.residual_sum / tally.overlap : 0.0;
}

// The ground truth in the frame of the trajectory stitched by: carried onto
// it at the first frame stitched (the two start at different places).
bool truth_path(const hal::EurocDataset& ds, const Plan& plan, std::vector<RobotPose>& path) {
    std::vector<StampedPose> truth;
    for (const hal::GroundTruthPose& g : ds.groundtruth)
        truth.push_back(StampedPose{g.t, RobotPose{g.x, g.y, g.yaw}});
    RobotPose at_start;
    if (!mosaic::pose_at(truth, ds.frames[plan.frames.front()].t, kMaxPoseGapNs, at_start))
        return false;
    for (const StampedPose& s : truth)
        path.push_back(mosaic::carry(at_start, plan.poses.front(), s.pose));
    return true;
}

void draw_trajectories(const hal::EurocDataset& ds, const Plan& plan,
                       const std::vector<StampedPose>& track, mosaic::RgbImage& img,
                       const mosaic::MosaicGrid& grid, MosaicSummary& sum) {
    // Half a millimetre wide, at least 2 px.
    const int width = std::clamp(static_cast<int>(std::lround(0.5e-3 / grid.m_per_px)), 2, 12);
    std::vector<RobotPose> truth;
    if (!ds.groundtruth.empty()) {
        sum.groundtruth_drawn = truth_path(ds, plan, truth);
        if (!sum.groundtruth_drawn)
            std::fprintf(stderr,
                         "suelo mosaic: the ground truth does not cover the first frame: not "
                         "drawn\n");
        mosaic::draw_path(img, grid, truth, kTruthColour, width);
    }
    std::vector<RobotPose> path;
    for (const StampedPose& s : track)
        path.push_back(s.pose);
    mosaic::draw_path(img, grid, path, kTrackColour, width);
}

// Where the mosaic lies, for the station: JSON in the "suelo-mosaic" chunk.
PngText png_text(const MosaicOptions& opt, const mosaic::MosaicGrid& g, const MosaicSummary& sum) {
    char json[400];
    std::snprintf(json, sizeof json,
                  "{\"top_x_m\":%.9g,\"left_y_m\":%.9g,\"m_per_px\":%.9g,\"width\":%d,"
                  "\"height\":%d,\"poses\":\"%s\",\"frames\":%zu,\"residual\":%.3f}",
                  g.top_x, g.left_y, g.m_per_px, g.width, g.height,
                  opt.trajectory.empty() ? "suelo" : "file", sum.frames_used, sum.residual);
    return PngText{
        {"suelo-mosaic", json},
        {"Title", "suelo floor mosaic of " + opt.dataset},
        {"Comment", "stitched by " + sum.poses_from +
                        " (red); the dataset's ground truth in blue. x forward at the start is "
                        "up, y left is left; the top-left corner is at x = top_x_m, y = "
                        "left_y_m, m_per_px metres a pixel"},
    };
}

}  // namespace

int run_mosaic(const MosaicOptions& opt, const Config& cfg, MosaicSummary& sum) {
    hal::LinuxClock wall;
    const hal::TimeNs wall0 = wall.now();
    hal::EurocDataset ds;
    std::string error;
    if (!hal::load_euroc(opt.dataset, ds, error)) {
        std::fprintf(stderr, "suelo mosaic: %s\n", error.c_str());
        return 1;
    }
    sum.frames_in_dataset = ds.frames.size();
    // Opened now so that a bad --out is told before the work, not after; the
    // PNG is written beside it and renamed over it when complete, so a
    // failed run leaves the old file as it was (base/durable_file.h).
    DurableFile out;
    if (!out.open(opt.out, error)) {
        std::fprintf(stderr, "suelo mosaic: %s\n", error.c_str());
        return 1;
    }
    std::vector<StampedPose> track;
    Plan plan;
    mosaic::MosaicGrid grid;
    if (!load_poses(opt, cfg, track, sum) || !plan_frames(opt, ds, track, plan, sum) ||
        !choose_grid(opt, ds, plan, grid, sum))
        return 1;
    if (!opt.quiet)
        std::fprintf(stderr, "suelo mosaic: %zu frames onto %d x %d px at %.3f mm/px (%.0f MB)\n",
                     plan.frames.size(), grid.width, grid.height, 1e3 * grid.m_per_px,
                     11e-6 * grid.width * grid.height);
    mosaic::FloorMosaic m(grid, ds.camera, ds.width, ds.height, flat_gains(ds, cfg));
    stitch(opt, ds, cfg, plan, m, sum);
    if (sum.frames_used == 0) {
        std::fprintf(stderr, "suelo mosaic: %s: no frame could be read\n", opt.dataset.c_str());
        return 1;
    }
    sum.width = grid.width;
    sum.height = grid.height;
    sum.mm_per_px = 1e3 * grid.m_per_px;
    sum.gradient = m.mean_gradient();
    mosaic::RgbImage img = mosaic::render(m, kBackground);
    sum.memory_mb = 1e-6 * static_cast<double>(m.memory_bytes() + img.pixels.size());
    draw_trajectories(ds, plan, track, img, grid, sum);
    if (!write_rgb_png(out.stream(), img.width, img.height, img.pixels.data(),
                       png_text(opt, grid, sum), error)) {
        std::fprintf(stderr, "suelo mosaic: %s: %s\n", opt.out.c_str(), error.c_str());
        return 1;
    }
    if (!out.commit(error)) {
        std::fprintf(stderr, "suelo mosaic: %s\n", error.c_str());
        return 1;
    }
    sum.wall_s = 1e-9 * static_cast<double>(wall.now() - wall0);
    return 0;
}

void print_mosaic_summary(const MosaicSummary& s, FILE* out) {
    std::fprintf(out,
                 "poses         %s\n"
                 "frames        %zu of %zu stitched (no pose %zu, unreadable %zu)\n"
                 "mosaic        %d x %d px, %.1f x %.1f mm at %.3f mm/px\n"
                 "residual      %.2f grey levels mean over the overlaps, worst %.2f (frame %zu)\n"
                 "sharpness     %.2f grey levels/px mean gradient\n"
                 "exposure      gain %.3f..%.3f\n"
                 "trajectory    red%s\n"
                 "memory        %.0f MB\n"
                 "time          %.1f s\n",
                 s.poses_from.c_str(), s.frames_used, s.frames_in_dataset, s.no_pose, s.unreadable,
                 s.width, s.height, s.width * s.mm_per_px, s.height * s.mm_per_px, s.mm_per_px,
                 s.residual, s.worst_residual, s.worst_frame, s.gradient, s.gain_min, s.gain_max,
                 s.groundtruth_drawn ? ", ground truth blue" : "", s.memory_mb, s.wall_s);
}

}  // namespace suelo
