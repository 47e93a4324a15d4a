// The floor map's matcher (map/floor_match.h) on the simulator's floor
// texture: ms per match (a wide search, as when the map is not tracked,
// and the narrow one once it is), how well a true revisit is found from a
// drifted prediction, and how often floors that do not overlap are taken
// for a match - the wrong-closure rate, over tens of thousands of tries.
// A wrong closure needs two keyframes to agree on the same wrong pose as
// well (FloorMap), so a single match's rate bounds it from above.
// Numbers only, never pass/fail. `bench_map N` runs N times the tries
// (N = 6: 3 10^4 narrow and 3000 wide stranger matches).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

#include "hal/sim/floor_texture.h"
#include "map/floor_match.h"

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

FloorImage view(const FloorGrid& g, const sim::FloorTexture& f, const Se2& pose, double noise,
                std::mt19937& rng) {
    std::normal_distribution<double> n(0.0, noise);
    FloorImage img;
    img.pixels.resize(static_cast<size_t>(g.cells) * g.cells);
    for (int r = 0; r < g.cells; ++r)
        for (int c = 0; c < g.cells; ++c) {
            double X, Y;
            g.to_floor(c, r, X, Y);
            const Se2 w = compose(pose, Se2{X, Y, 0});
            const double v = f.at(w.x, w.y) + n(rng);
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

}  // namespace

int main(int argc, char** argv) {
    const int scale = argc > 1 ? std::max(1, std::atoi(argv[1])) : 1;
    const FloorGrid g = grid();
    const sim::FloorTexture floor(7);
    FloorMatcher m(g, MatchParams{});
    std::printf("bench_map: %d x %d cells of %.3f mm (the robot's floor grid)\n", g.cells, g.cells,
                1e3 * g.resolution_m);
    revisits(m, g, floor, 100 * scale, 0);
    revisits(m, g, floor, 200 * scale, 4);
    strangers(m, g, floor, 500 * scale, 0);
    strangers(m, g, floor, 5000 * scale, 4);
    return 0;
}
