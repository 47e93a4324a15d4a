#include "firmware/mapping/map_worker.h"

#include <time.h>
#include <unistd.h>

#include <chrono>
#include <cmath>

#include "base/log.h"

namespace suelo {
namespace {

double thread_cpu_s() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// A loaded keyframe is an earlier pass whatever its time said.
constexpr int64_t kSavedKeyframeTime = INT64_MIN / 4;

}  // namespace

MapWorker::MapWorker(const CameraGeometry& cam, int width, int height, const MapWorkerParams& p)
    : p_(p),
      sampler_(cam, width, height),
      map_(sampler_.grid(), p.map),
      scratch_(sampler_.make_image()) {}

MapWorker::~MapWorker() {
    stop();
}

bool MapWorker::ok(std::string& why) const {
    if (sampler_.ok()) return true;
    why = "the camera sees too little floor for a floor map grid";
    return false;
}

int MapWorker::load(const std::string& path, std::string& error) {
    map::SavedMap saved;
    if (map::load_map(path, saved, error, static_cast<uint32_t>(p_.map.max_keyframes)) != 0) {
        if (error.find(" allowed)") != std::string::npos) error += " (map.max_keyframes)";
        return -1;
    }
    if (saved.keyframes.size() < 2)
        return error = path + ": " + std::to_string(saved.keyframes.size()) +
                       (saved.keyframes.size() == 1 ? " keyframe" : " keyframes") +
                       ": localizing in a map needs at least two",
               -1;
    const std::string mismatch = map::grid_mismatch(saved.grid, sampler_.grid());
    if (!mismatch.empty()) return error = path + ": " + mismatch, -1;
    for (const map::SavedKeyframe& k : saved.keyframes)
        if (k.described)
            map_.add_fixed_keyframe(kSavedKeyframeTime, k.pose, k.image, k.descriptor,
                                    k.repetitive);
        else  // an older map file: worked out now
            map_.add_fixed_keyframe(kSavedKeyframeTime, k.pose, k.image);
    if (!p_.start_known && !map_.set_lost())
        return error = "map.start = unknown: the camera's floor grid (" +
                       std::to_string(sampler_.grid().cells) +
                       " cells a side) is too small to search the map (at least " +
                       std::to_string(map::FloorRelocalizer::min_cells(p_.map.relocalize)) + ")",
               -1;
    LOG_INFO("map", "%s: %zu keyframes loaded, start %s", path.c_str(), saved.keyframes.size(),
             p_.start_known ? "at its origin" : "unknown");
    return 0;
}

int MapWorker::save(const std::string& path, std::string& error) const {
    map::SavedMap out;
    out.grid = sampler_.grid();
    for (const map::Keyframe& k : map_.keyframes())
        out.keyframes.push_back(map::SavedKeyframe{k.t_ns == kSavedKeyframeTime ? 0 : k.t_ns,
                                                   map_.graph().node(k.node), k.image, true,
                                                   k.repetitive, k.descriptor});
    // load() refuses what no robot could localize in: not saved either.
    if (out.keyframes.size() < 2)
        return error = path + ": not saved: " + std::to_string(out.keyframes.size()) +
                       (out.keyframes.size() == 1 ? " keyframe" : " keyframes") +
                       " (localizing in a map needs at least two: drive more of the floor, or "
                       "a longer --from/--until window)",
               -1;
    return map::save_map(path, out, error);
}

void MapWorker::start() {
    // A new map's origin is the odometry's, and so is a loaded map's from a
    // known start (the robot starts where it started then): identity from
    // the first frame. From an unknown start, nothing until found.
    latest_.localized = map_.localized();
    out_.push(latest_);
    if (!p_.threaded || running_.exchange(true)) return;
    thread_ = std::thread([this] { run(); });
}

void MapWorker::stop() {
    if (!running_.exchange(false)) return;
    thread_.join();
    MapFrame f;  // what was queued when it stopped
    while (in_.pop(f))
        process(f);
}

void MapWorker::run() {
    // Below the real-time loops: SCHED_OTHER at the lowest priority.
    if (nice(19) == -1) LOG_WARN("map", "map thread: could not lower its priority");
    MapFrame& f = thread_frame_;  // 16 KB: not on the thread's stack
    while (running_.load(std::memory_order_acquire)) {
        if (!in_.pop(f)) {
            std::this_thread::sleep_for(std::chrono::milliseconds(2));
            continue;
        }
        const double t0 = thread_cpu_s();
        process(f);
        busy_s_ += thread_cpu_s() - t0;
    }
}

void MapWorker::process(const MapFrame& f) {
    if (f.cells != sampler_.grid().cells) return;
    std::copy(f.pixels, f.pixels + scratch_.pixels.size(), scratch_.pixels.begin());
    const uint64_t accepted = map_.stats().accepted;
    map_.add(f.t_ns, f.odom, scratch_);
    ++frames_seen_;
    if (!map_.localized() || (map_.stats().accepted == accepted && latest_.localized)) return;
    // A closure, or found: the new correction, and whether it moved the map pose.
    const Se2 was = compose(latest_.map_from_odom, f.odom);
    const Se2 now = compose(map_.correction(), f.odom);
    if (!latest_.localized || std::hypot(now.x - was.x, now.y - was.y) > p_.reset_m ||
        std::fabs(now.yaw - was.yaw) > p_.reset_deg * M_PI / 180)
        ++latest_.resets;
    latest_.map_from_odom = map_.correction();
    latest_.closures = static_cast<uint32_t>(map_.stats().accepted);
    latest_.localized = true;
    out_.push(latest_);  // inline, the same ring: pushed and popped on one thread
}

bool MapWorker::floor(const MapFrame& f) {
    if (!p_.threaded) {
        const auto t0 = std::chrono::steady_clock::now();
        process(f);
        busy_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        return true;
    }
    return in_.push(f);
}

bool MapWorker::correction(MapCorrection& out) {
    return out_.pop_latest(out);
}

MapWorkerStats MapWorker::stats() const {
    MapWorkerStats s;
    s.map = map_.stats();
    s.frames_seen = frames_seen_;
    s.busy_s = busy_s_;
    return s;
}

}  // namespace suelo
