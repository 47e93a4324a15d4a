// The floor map's matcher (map/floor_match.h) on the simulator's floor
// texture: ms per match (a wide search, as when the map is not tracked,
// and the narrow one once it is), how well a true revisit is found from a
// drifted prediction, and how often floors that do not overlap are taken
// for a match - the wrong-closure rate, over tens of thousands of tries.
// A wrong closure needs two keyframes to agree on the same wrong pose as
// well (FloorMap), so a single match's rate bounds it from above.
// Then the unknown start (map/floor_relocalizer.h, FloorMap::set_lost): a
// map taught along a 20 cm square, the robot put down anywhere on it at any
// heading, driving on: frames until localized, the error then, wrong
// localizations; put down on floor the map never saw: any localization is
// wrong; and on a floor that repeats every 10 cm (the map holds copies):
// it must refuse, or be right.
// Then the index (map/floor_index.h) against the map's size: localized,
// wrong, the time to it, on maps of 10 m of path (`bench_map --index
// TRIALS MAX_M`: 100 and 1000 m as well).
// Numbers only, never pass/fail. `bench_map N` runs N times the tries
// (N = 6: 3 10^4 narrow and 3000 wide stranger matches).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <random>
#include <string>
#include <vector>

#include "hal/sim/floor_texture.h"
#include "map/floor_index.h"
#include "map/floor_map.h"
#include "map/floor_match.h"
#include "map/map_file.h"

using namespace suelo;
using namespace suelo::map;
using Clock = std::chrono::steady_clock;

namespace {

constexpr double kDeg = M_PI / 180.0;

FloorGrid grid() {
    FloorGrid g;
    g.cells = 112;  // the robot's camera: 640 x 480 at 0.13 mm a pixel
    g.resolution_m = 0.000524;
    return g;
}

// The procedural floor, or the same repeating every `period_m` (> 0).
struct BenchFloor {
    const sim::FloorTexture& tex;
    double period_m = 0;
    double at(double X, double Y) const {
        if (period_m > 0) {
            X -= period_m * std::floor(X / period_m);
            Y -= period_m * std::floor(Y / period_m);
        }
        return tex.at(X, Y);
    }
};

// ss > 1: ss x ss points a cell averaged, as a camera's pixels integrate
// (one point aliases the 0.4 mm texture at 0.52 mm cells).
template <typename Floor>
FloorImage view(const FloorGrid& g, const Floor& f, const Se2& pose, double noise,
                std::mt19937& rng, int ss = 1) {
    std::normal_distribution<double> n(0.0, noise);
    FloorImage img;
    img.pixels.resize(static_cast<size_t>(g.cells) * g.cells);
    for (int r = 0; r < g.cells; ++r)
        for (int c = 0; c < g.cells; ++c) {
            double sum = 0;
            for (int i = 0; i < ss * ss; ++i) {
                double X, Y;
                g.to_floor(c + (i % ss + 0.5) / ss - 0.5, r + (i / ss + 0.5) / ss - 0.5, X, Y);
                const Se2 w = compose(pose, Se2{X, Y, 0});
                sum += f.at(w.x, w.y);
            }
            const double v = sum / (ss * ss) + n(rng);
            img.pixels[r * g.cells + c] = static_cast<uint8_t>(std::clamp(v + 0.5, 0.0, 255.0));
        }
    return img;
}

double ms_since(Clock::time_point t0, int n) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count() / n;
}

// True revisits: the same place seen again with noise, 3 mm and 2 deg off.
void revisits(FloorMatcher& m, const FloorGrid& g, const sim::FloorTexture& f, int n, int radius) {
    std::mt19937 rng(2);
    std::uniform_real_distribution<double> place(-2.0, 2.0), turn(-M_PI, M_PI), off(-1.0, 1.0);
    int found = 0;
    double worst = 0;
    const auto t0 = Clock::now();
    for (int i = 0; i < n; ++i) {
        const Se2 key{place(rng), place(rng), turn(rng)};
        const Se2 cur = compose(key, Se2{0.004 * off(rng), 0.004 * off(rng), 3 * kDeg * off(rng)});
        const Se2 truth = between(key, cur);
        const double drift = radius > 4 ? 0.003 : 0.001;
        const Se2 pred{truth.x + drift * off(rng), truth.y + drift * off(rng),
                       truth.yaw + 2 * kDeg * off(rng)};
        const MatchResult r =
            m.match(view(g, f, key, 2.0, rng), view(g, f, cur, 2.0, rng), pred, radius);
        if (!r.ok()) continue;
        ++found;
        worst = std::max(
            worst, std::hypot(r.key_from_current.x - truth.x, r.key_from_current.y - truth.y));
    }
    std::printf(
        "revisits   radius %2d cells: %d of %d found, worst error %.3f mm, %.2f ms a match "
        "(with rendering)\n",
        radius, found, n, 1e3 * worst, ms_since(t0, n));
}

// Floors that do not overlap (pairs from a pool of 300 places 4 m apart
// at most): any match accepted is a wrong closure.
void strangers(FloorMatcher& m, const FloorGrid& g, const sim::FloorTexture& f, int n, int radius) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> place(-2.0, 2.0), turn(-M_PI, M_PI);
    std::vector<FloorImage> pool;
    for (int i = 0; i < 300; ++i)
        pool.push_back(view(g, f, Se2{place(rng), place(rng), turn(rng)}, 2.0, rng));
    std::uniform_int_distribution<size_t> pick(0, pool.size() - 1);
    int wrong = 0;
    double best = -1;
    const auto t0 = Clock::now();
    for (int i = 0; i < n; ++i) {
        const size_t a = pick(rng), b = (a + 1 + pick(rng) % (pool.size() - 1)) % pool.size();
        const MatchResult r = m.match(pool[a], pool[b], Se2{}, radius);
        best = std::max(best, r.zncc);
        if (r.ok()) ++wrong;
    }
    std::printf(
        "strangers  radius %2d cells: %d of %d accepted (wrong-closure rate < %.1e), best "
        "ZNCC %.3f, %.2f ms a match\n",
        radius, wrong, n, wrong ? static_cast<double>(wrong) / n : 3.0 / n, best, ms_since(t0, n));
}

// A point of the taught square (20 cm sides from the origin, 4 mm steps,
// counter-clockwise): its pose after s metres.
Se2 on_square(double s) {
    constexpr double kSide = 0.2;
    s -= 4 * kSide * std::floor(s / (4 * kSide));
    const int side = static_cast<int>(s / kSide);
    const double along = s - side * kSide;
    const double corners[4][2] = {{0, 0}, {kSide, 0}, {kSide, kSide}, {0, kSide}};
    const double yaw = side * M_PI / 2;
    return Se2{corners[side][0] + along * std::cos(yaw), corners[side][1] + along * std::sin(yaw),
               yaw};
}

// The map of one lap, as loaded from a file, start unknown.
FloorMap taught(const FloorGrid& g, const BenchFloor& f) {
    std::mt19937 rng(5);
    FloorMap teach(g, FloorMapParams{});
    int64_t t = 0;
    for (double s = 0; s < 0.8 + 1e-9; s += 0.004)
        teach.add(t += 80000000, on_square(s), view(g, f, on_square(s), 2.0, rng, 2));
    FloorMap lost(g, FloorMapParams{});
    for (size_t k = 0; k < teach.keyframes().size(); ++k)
        lost.add_fixed_keyframe(INT64_MIN / 4, teach.graph().node(teach.keyframes()[k].node),
                                FloorImage{teach.key_image(k)});
    lost.set_lost();
    return lost;
}

struct Trials {
    int runs = 0, localized = 0, wrong = 0, frames = 0;
    uint64_t searches = 0, ambiguous = 0;
    double worst_mm = 0, ms = 0;
};

// Where a robot driving the square from arc length s0, either way, `off`
// to its left, is after k frames of 4 mm.
Se2 driving(double s0, bool reverse, double off, int k) {
    Se2 p = on_square(s0 + (reverse ? -0.004 : 0.004) * k);
    if (reverse) p.yaw += M_PI;
    return compose(p, Se2{0, off, 0});
}

// One robot put down (the map frame pose `at(k)` after k frames), for up
// to 30 frames with its odometry from zero (0.3 % scale error).
template <typename At>
void put_down(const FloorMap& proto, const FloorGrid& g, const BenchFloor& f, At at, bool on_map,
              std::mt19937& rng, Trials& out) {
    FloorMap m = proto;
    Se2 odom;
    const auto t0 = Clock::now();
    for (int k = 0; k < 30; ++k) {
        const Se2 truth = at(k);
        if (k > 0) {
            const Se2 d = between(at(k - 1), truth);
            odom = compose(odom, Se2{d.x * 1.003, d.y * 1.003, d.yaw});
        }
        m.add(1000000000 + k * int64_t{80000000}, odom, view(g, f, truth, 2.0, rng, 2));
        if (!m.localized()) continue;
        const Se2 mapped = compose(m.correction(), odom);
        const double e = std::hypot(mapped.x - truth.x, mapped.y - truth.y);
        ++out.localized;
        out.frames += k + 1;
        if (!on_map || e > 0.002) ++out.wrong;
        out.worst_mm = std::max(out.worst_mm, on_map ? 1e3 * e : 0.0);
        break;
    }
    out.ms += std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    out.searches += m.stats().searches;
    out.ambiguous += m.stats().ambiguous;
    ++out.runs;
}

void print_trials(const char* what, const Trials& t) {
    std::printf(
        "%s %d of %d localized (%d wrong), %.1f frames to it (4 mm apart), then within %.3f "
        "mm; %llu searches (%llu ambiguous), %.0f ms a search\n",
        what, t.localized, t.runs, t.wrong, t.localized ? double(t.frames) / t.localized : 0.0,
        t.worst_mm, static_cast<unsigned long long>(t.searches),
        static_cast<unsigned long long>(t.ambiguous), t.searches ? t.ms / t.searches : 0.0);
}

void unknown_starts(const FloorGrid& g, const sim::FloorTexture& tex, int n) {
    std::mt19937 rng(9);
    std::uniform_real_distribution<double> along(0.0, 0.8), off(-0.002, 0.002), unit(0.0, 1.0);
    const BenchFloor floor{tex, 0};
    const FloorMap proto = taught(g, floor);
    std::printf("unknown start: a map of %zu keyframes (one lap of a 20 cm square)\n",
                proto.keyframes().size());
    Trials on, off_map, copies;
    for (int i = 0; i < n; ++i) {  // along the path, either way, a little off it
        const double s0 = along(rng), lateral = off(rng);
        const bool reverse = unit(rng) < 0.5;
        put_down(
            proto, g, floor, [&](int k) { return driving(s0, reverse, lateral, k); }, true, rng,
            on);
    }
    print_trials("  on the map:  ", on);
    for (int i = 0; i < n; ++i) {  // 1-2 m away: floor it never saw
        const Se2 p{1.0 + along(rng), -1.0 - along(rng), 6 * unit(rng)};
        put_down(
            proto, g, floor,
            [&](int k) {
                return compose(p, Se2{0.004 * k, 0, 0});
            },
            false, rng, off_map);
    }
    print_trials("  off the map: ", off_map);
    const BenchFloor repeating{tex, 0.1};
    const FloorMap proto_copies = taught(g, repeating);
    for (int i = 0; i < n; ++i) {
        const double s0 = along(rng);
        const bool reverse = unit(rng) < 0.5;
        put_down(
            proto_copies, g, repeating, [&](int k) { return driving(s0, reverse, 0, k); }, true,
            rng, copies);
    }
    print_trials("  10 cm repeat:", copies);
}

// The index at the size of a building (map/floor_index.h): maps of 10,
// 100 and 1000 m of path, in lines of up to 10 m 10 cm apart (no view
// overlaps another line's), a keyframe every 8 mm as the map keeps them;
// the robot put down on a line (either way, up to 2 mm off it) or on floor
// the map never saw. Host time to localize counts the map's work only
// (FloorMap::add), not the rendering of the frames, in the thread's CPU
// time (the machine may be shared).
double cpu_ms() {
    timespec t;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return 1e3 * static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_nsec);
}

struct Path {
    double length_m = 0, line_m = 10;
    Se2 at(double s) const {  // arc length s along the lines, each driven the other way
        const int line = static_cast<int>(s / line_m);
        const double along = s - line * line_m;
        return line % 2 ? Se2{line_m - along, 0.1 * line, M_PI} : Se2{along, 0.1 * line, 0};
    }
};

// ss: the views' supersampling (bench_map's views).
FloorMap mapped_path(const FloorGrid& g, const BenchFloor& f, const Path& path, double& build_s,
                     int ss = 2) {
    std::mt19937 rng(11);
    FloorMapParams p;
    p.max_keyframes = static_cast<size_t>(path.length_m / 0.008) + 16;
    FloorMap m(g, p);
    FloorIndex index(g, p.index);
    const auto t0 = Clock::now();
    for (double s = 0; s < path.length_m; s += 0.008) {
        const FloorImage img = view(g, f, path.at(s), 2.0, rng, ss);
        PackedFloor packed;
        pack_floor(img, packed);
        FloorImage kept = img;
        unpack_floor(packed, kept);
        FloorDescriptor d;
        index.describe(kept, d);
        // As a saved map of version 3 loads: described, the repetition known
        // (this floor never repeats).
        m.add_fixed_keyframe(INT64_MIN / 4, path.at(s), packed, d, false);
    }
    build_s = std::chrono::duration<double>(Clock::now() - t0).count();
    m.set_lost();
    return m;
}

struct Localizations {
    int runs = 0, localized = 0, wrong = 0, frames = 0;
    uint64_t searches = 0;
    double ms = 0, worst_ms = 0, worst_mm = 0, total_ms = 0;
};

// One robot put down: its frames rendered first, then fed to the map
// (timed) until localized, up to 30 frames; 0.3 % odometry scale error.
template <typename At>
void localize(const FloorMap& proto, const FloorGrid& g, const BenchFloor& f, At at, bool on_map,
              std::mt19937& rng, Localizations& out) {
    std::vector<FloorImage> frames;
    for (int k = 0; k < 30; ++k)
        frames.push_back(view(g, f, at(k), 2.0, rng, 2));
    FloorMap m = proto;
    Se2 odom;
    double ms = 0;
    ++out.runs;
    for (int k = 0; k < 30; ++k) {
        if (k > 0) {
            const Se2 d = between(at(k - 1), at(k));
            odom = compose(odom, Se2{d.x * 1.003, d.y * 1.003, d.yaw});
        }
        const double t0 = cpu_ms();
        m.add(1000000000 + k * int64_t{80000000}, odom, frames[static_cast<size_t>(k)]);
        ms += cpu_ms() - t0;
        if (!m.localized()) continue;
        const Se2 mapped = compose(m.correction(), odom);
        const double e = std::hypot(mapped.x - at(k).x, mapped.y - at(k).y);
        ++out.localized;
        out.frames += k + 1;
        if (!on_map || e > 0.002) ++out.wrong;
        out.worst_mm = std::max(out.worst_mm, on_map ? 1e3 * e : 0.0);
        out.ms += ms;
        out.worst_ms = std::max(out.worst_ms, ms);
        break;
    }
    out.searches += m.stats().searches;
    out.total_ms += ms;
}

void index_at_size(const FloorGrid& g, const sim::FloorTexture& tex, double length_m, int n) {
    const BenchFloor floor{tex, 0};
    Path path;
    path.length_m = length_m;
    path.line_m = std::min(10.0, length_m);
    double build_s = 0;
    const FloorMap proto = mapped_path(g, floor, path, build_s);
    std::mt19937 rng(13);
    std::uniform_real_distribution<double> along(0.0, length_m - 0.2), off(-0.002, 0.002),
        unit(0.0, 1.0);
    Localizations on, off_map;
    for (int i = 0; i < n; ++i) {
        const double s0 = along(rng), lateral = off(rng);
        const bool reverse = unit(rng) < 0.5;
        localize(
            proto, g, floor,
            [&](int k) {
                Se2 p = path.at(s0 + (reverse ? -0.004 : 0.004) * k);
                if (reverse) p.yaw += M_PI;
                return compose(p, Se2{0, lateral, 0});
            },
            true, rng, on);
    }
    // Unseen floor: a metre beside the mapped lines.
    for (int i = 0; i < n; ++i) {
        const Se2 p{unit(rng) * path.line_m, -1.0 - unit(rng), 6 * unit(rng)};
        localize(
            proto, g, floor,
            [&](int k) {
                return compose(p, Se2{0.004 * k, 0, 0});
            },
            false, rng, off_map);
    }
    const MapStats& s = proto.stats();
    std::printf(
        "%6.0f m %7zu %8.1f %7.1f | %2d/%-2d %2d wrong %4.1f frames %8.1f ms (worst %7.1f) "
        "%6.3f mm | %2d/%-2d localized, %3llu searches %7.1f ms a search | built in %.0f s\n",
        length_m, s.keyframes, s.bytes / 1e6, s.index_bytes / 1e3, on.localized, on.runs, on.wrong,
        on.localized ? double(on.frames) / on.localized : 0.0,
        on.localized ? on.ms / on.localized : 0.0, on.worst_ms, on.worst_mm, off_map.localized,
        off_map.runs, static_cast<unsigned long long>(off_map.searches),
        off_map.searches ? off_map.total_ms / off_map.searches : 0.0, build_s);
    std::fflush(stdout);  // a row at a time: the large maps take minutes
}

void index_table(const FloorGrid& g, const sim::FloorTexture& tex, int n, double max_m) {
    std::printf(
        "index: path  keyframes  floor MB  index KB | on the map: localized, wrong, frames to "
        "it, host ms to it, error | floor never seen\n");
    for (double length_m : {10.0, 100.0, 1000.0})
        if (length_m <= max_m) index_at_size(g, tex, length_m, n);
}

// The unknown start on a map of any size, cheap to run under qemu (to be
// counted in ARM instructions; not yet done): `bench_map --arm-prepare DIR` renders (on the host:
// it is most of the work, and slow under qemu) 1 m of mapped path and 16 views of floor never
// driven into DIR/trial.map, and the frames of a robot put down on the path into DIR/frames;
// `bench_map --arm-trial DIR KEYFRAMES` loads them, fills the map up to KEYFRAMES keyframes with
// the unseen views in turn, each given a descriptor at random (the scan costs the same as a real
// map's, and any filler the index shortlists costs the search at any yaw a wrong candidate does),
// and localizes: ArmTrial::run, what the map does until localized, is what is counted.
constexpr double kArmStart = 0.6345, kArmOff = 0.0013;
constexpr int kArmFrames = 20, kArmUnseen = 16;

Se2 arm_truth(const Path& path, int k) {
    return compose(path.at(kArmStart + 0.004 * k), Se2{0, kArmOff, 0});
}

Path arm_path() {
    Path path;
    path.length_m = path.line_m = 1.0;
    return path;
}

int arm_prepare(const FloorGrid& g, const sim::FloorTexture& tex, const std::string& dir) {
    const BenchFloor floor{tex, 0};
    const Path path = arm_path();
    double build_s = 0;
    FloorMap m = mapped_path(g, floor, path, build_s);
    SavedMap out;
    out.grid = g;
    for (const Keyframe& k : m.keyframes())
        out.keyframes.push_back(
            SavedKeyframe{0, m.graph().node(k.node), k.image, true, k.repetitive, k.descriptor});
    std::mt19937 rng(17);
    for (int i = 0; i < kArmUnseen; ++i) {
        SavedKeyframe k{0, Se2{100.0 + 0.1 * i, 0, 0}, {}, true, false, {}};
        pack_floor(view(g, floor, Se2{-5.0 - 0.1 * i, 3.0, 0.0}, 2.0, rng, 2), k.image);
        out.keyframes.push_back(k);
    }
    std::string error;
    if (save_map(dir + "/trial.map", out, error) != 0) return std::puts(error.c_str()), 1;
    FILE* f = std::fopen((dir + "/frames").c_str(), "wb");
    if (!f) return std::perror(dir.c_str()), 1;
    for (int k = 0; k < kArmFrames; ++k) {
        const FloorImage img = view(g, floor, arm_truth(path, k), 2.0, rng, 2);
        std::fwrite(img.pixels.data(), 1, img.pixels.size(), f);
    }
    return std::fclose(f) == 0 ? 0 : 1;
}

struct ArmTrial {
    FloorMap* map = nullptr;
    const std::vector<FloorImage>* frames = nullptr;
    int localized_after = -1;
    __attribute__((noinline)) void run() {
        for (size_t k = 0; k < frames->size() && localized_after < 0; ++k) {
            const Se2 odom{0.004 * static_cast<double>(k) * 1.003, 0, 0};
            map->add(1000000000 + static_cast<int64_t>(k) * 80000000, odom, (*frames)[k]);
            if (map->localized()) localized_after = static_cast<int>(k) + 1;
        }
    }
};

// The prepared map and frames, the map filled up to `keyframes`.
bool arm_load(const FloorGrid& g, const std::string& dir, size_t keyframes, FloorMap& m,
              std::vector<FloorImage>& frames) {
    SavedMap saved;
    std::string error;
    if (load_map(dir + "/trial.map", saved, error) != 0) return std::puts(error.c_str()), false;
    const size_t real = saved.keyframes.size() - kArmUnseen;
    for (size_t k = 0; k < real; ++k) {
        const SavedKeyframe& s = saved.keyframes[k];
        m.add_fixed_keyframe(INT64_MIN / 4, s.pose, s.image, s.descriptor, s.repetitive);
    }
    std::mt19937 rng(19);
    std::uniform_int_distribution<int> component(-24, 24);
    for (size_t k = real; k < keyframes; ++k) {
        FloorDescriptor d;
        for (int8_t& v : d)
            v = static_cast<int8_t>(component(rng));
        m.add_fixed_keyframe(INT64_MIN / 4, Se2{100.0 + 0.008 * static_cast<double>(k), 0, 0},
                             saved.keyframes[real + k % kArmUnseen].image, d, false);
    }
    FILE* f = std::fopen((dir + "/frames").c_str(), "rb");
    if (!f) return std::perror(dir.c_str()), false;
    frames.assign(kArmFrames, FloorImage{std::vector<uint8_t>(g.cells * g.cells)});
    size_t got = 0;
    for (FloorImage& img : frames)
        got += std::fread(img.pixels.data(), 1, img.pixels.size(), f);
    std::fclose(f);
    return got == static_cast<size_t>(kArmFrames) * g.cells * g.cells && m.set_lost();
}

int arm_trial(const FloorGrid& g, const std::string& dir, size_t keyframes) {
    FloorMapParams p;
    p.max_keyframes = std::max<size_t>(keyframes, 256);
    FloorMap m(g, p);
    std::vector<FloorImage> frames;
    if (!arm_load(g, dir, keyframes, m, frames)) return 1;
    ArmTrial trial{&m, &frames};
    const double t0 = cpu_ms();
    trial.run();
    const double ms = cpu_ms() - t0;
    const int k = std::max(0, trial.localized_after - 1);
    const Se2 at = compose(m.correction(), Se2{0.004 * k * 1.003, 0, 0});
    const Se2 truth = arm_truth(arm_path(), k);
    std::printf(
        "arm trial: %zu keyframes, localized after %d frames (%llu searches), %.3f mm off, "
        "%.1f ms CPU\n",
        m.keyframes().size(), trial.localized_after,
        static_cast<unsigned long long>(m.stats().searches),
        1e3 * std::hypot(at.x - truth.x, at.y - truth.y), ms);
    return trial.localized_after > 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
    const FloorGrid g = grid();
    const sim::FloorTexture floor(7);
    if (argc > 1 && std::string(argv[1]) == "--index") {  // --index [TRIALS [MAX_M]]
        index_table(g, floor, argc > 2 ? std::max(1, std::atoi(argv[2])) : 10,
                    argc > 3 ? std::atof(argv[3]) : 1000.0);
        return 0;
    }
    if (argc > 2 && std::string(argv[1]) == "--arm-prepare") return arm_prepare(g, floor, argv[2]);
    if (argc > 3 && std::string(argv[1]) == "--arm-trial")
        return arm_trial(g, argv[2], static_cast<size_t>(std::atol(argv[3])));
    const int scale = argc > 1 ? std::max(1, std::atoi(argv[1])) : 1;
    FloorMatcher m(g, MatchParams{});
    std::printf("bench_map: %d x %d cells of %.3f mm (the robot's floor grid)\n", g.cells, g.cells,
                1e3 * g.resolution_m);
    revisits(m, g, floor, 100 * scale, 0);
    revisits(m, g, floor, 200 * scale, 4);
    strangers(m, g, floor, 500 * scale, 0);
    strangers(m, g, floor, 5000 * scale, 4);
    unknown_starts(g, floor, 20 * scale);
    index_table(g, floor, 10 * scale, 10.0);
    return 0;
}
