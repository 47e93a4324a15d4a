// The floor map's parts on floors made up here: a smooth random texture
// (value noise on a 0.4 mm lattice), a repeating one (tiles), keyframe images
// taken from it at known poses. The matcher must find the true relative pose
// from a drifted prediction and refuse unrelated and repeating floors; the
// pose graph must close a drifted loop; the map must correct a second lap.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>

#include <zlib.h>

#include "map/floor_image.h"
#include "map/floor_index.h"
#include "map/floor_map.h"
#include "map/floor_match.h"
#include "map/floor_relocalizer.h"
#include "map/map_file.h"
#include "map/packed_floor.h"
#include "map/pose_graph.h"
#include "tests/support/cmocka.h"
#include "tests/support/dataset.h"
#include "tests/support/util.h"

using namespace suelo;
using namespace suelo::map;

namespace {

constexpr double kDeg = M_PI / 180.0;

// Grey level of the floor at world point (X, Y): bilinear value noise,
// `period_m` > 0 repeats it (tiles).
struct Floor {
    uint32_t seed = 1;
    double lattice_m = 0.0004;
    double period_m = 0;
    double lattice(int64_t i, int64_t j) const {
        if (period_m > 0) {
            const int64_t n = static_cast<int64_t>(std::lround(period_m / lattice_m));
            i = ((i % n) + n) % n;
            j = ((j % n) + n) % n;
        }
        uint64_t h = static_cast<uint64_t>(i) * 0x9E3779B97F4A7C15ull ^
                     static_cast<uint64_t>(j) * 0xC2B2AE3D27D4EB4Full ^
                     seed * 0x165667B19E3779F9ull;
        h ^= h >> 29;
        h *= 0xBF58476D1CE4E5B9ull;
        h ^= h >> 32;
        return 40.0 + 170.0 * static_cast<double>(h & 0xffff) / 65535.0;
    }
    double at(double X, double Y) const {
        const double u = X / lattice_m, v = Y / lattice_m;
        const int64_t i = static_cast<int64_t>(std::floor(u)),
                      j = static_cast<int64_t>(std::floor(v));
        const double fu = u - i, fv = v - j;
        return (1 - fu) * ((1 - fv) * lattice(i, j) + fv * lattice(i, j + 1)) +
               fu * ((1 - fv) * lattice(i + 1, j) + fv * lattice(i + 1, j + 1));
    }
};

FloorGrid test_grid() {
    FloorGrid g;
    g.cells = 96;
    g.resolution_m = 0.0005;
    g.centre_x = 0.0;
    g.centre_y = 0.0;
    return g;
}

// The floor image a robot at `pose` (world) sees; `gain` scales the light;
// ss > 1 averages ss x ss points per cell, as the camera's pixels do (one
// point per cell aliases the 0.4 mm texture: two views half a cell apart
// then differ more than a camera's would).
FloorImage view(const FloorGrid& g, const Floor& f, const Se2& pose, double gain = 1.0,
                int ss = 1) {
    FloorImage img;
    img.pixels.resize(static_cast<size_t>(g.cells) * g.cells);
    for (int r = 0; r < g.cells; ++r)
        for (int c = 0; c < g.cells; ++c) {
            double sum = 0;
            for (int i = 0; i < ss; ++i)
                for (int j = 0; j < ss; ++j) {
                    double X, Y;
                    g.to_floor(c + (j + 0.5) / ss - 0.5, r + (i + 0.5) / ss - 0.5, X, Y);
                    const Se2 w = compose(pose, Se2{X, Y, 0});
                    sum += f.at(w.x, w.y);
                }
            img.pixels[r * g.cells + c] =
                static_cast<uint8_t>(std::clamp(gain * sum / (ss * ss) + 0.5, 0.0, 255.0));
        }
    return img;
}

// A map file as version 1 wrote it (grey bytes a keyframe), `version` in
// its header, its checksum right.
std::string old_map_file(const FloorGrid& g, const std::vector<FloorImage>& images,
                         uint32_t version = 1) {
    std::string b = "SUELOMAP";
    auto put = [&](const void* p, size_t n) { b.append(static_cast<const char*>(p), n); };
    const uint32_t cells = static_cast<uint32_t>(g.cells), count = images.size();
    put(&version, 4), put(&cells, 4);
    put(&g.resolution_m, 8), put(&g.centre_x, 8), put(&g.centre_y, 8), put(&count, 4);
    for (size_t i = 0; i < images.size(); ++i) {
        const int64_t t = 1000 + static_cast<int64_t>(i);
        const double pose[3] = {0.01 * i, 0, 0};
        put(&t, 8), put(pose, 24), put(images[i].pixels.data(), images[i].pixels.size());
    }
    const uint32_t crc = static_cast<uint32_t>(
        crc32(crc32(0L, Z_NULL, 0), reinterpret_cast<const Bytef*>(b.data()), b.size()));
    put(&crc, 4);
    return b;
}

// Version 2 of the map file (packed floors, no flags, no descriptors).
std::string v2_map_file(const FloorGrid& g, const std::vector<PackedFloor>& images) {
    std::string b = "SUELOMAP";
    auto put = [&](const void* p, size_t n) { b.append(static_cast<const char*>(p), n); };
    const uint32_t version = 2, cells = static_cast<uint32_t>(g.cells), count = images.size();
    put(&version, 4), put(&cells, 4);
    put(&g.resolution_m, 8), put(&g.centre_x, 8), put(&g.centre_y, 8), put(&count, 4);
    for (size_t i = 0; i < images.size(); ++i) {
        const int64_t t = 2000 + static_cast<int64_t>(i);
        const double pose[3] = {0.008 * i, 0, 0};
        put(&t, 8), put(pose, 24), put(&images[i].lo, 1), put(&images[i].hi, 1);
        put(images[i].codes.data(), images[i].codes.size());
    }
    const uint32_t crc = static_cast<uint32_t>(
        crc32(crc32(0L, Z_NULL, 0), reinterpret_cast<const Bytef*>(b.data()), b.size()));
    put(&crc, 4);
    return b;
}

// A floor mapped along `lines` parallel lines of `length_m`, 10 cm apart
// (no view overlaps another line's), a keyframe every 8 mm.
std::vector<Se2> mapped_lines(int lines, double length_m) {
    std::vector<Se2> poses;
    for (int l = 0; l < lines; ++l)
        for (double s = 0; s < length_m; s += 0.008)
            poses.push_back(Se2{s, 0.1 * l, l % 2 ? M_PI : 0.0});
    return poses;
}

}  // namespace

static void test_sampler_grid_fits_the_camera(void**) {
    CameraGeometry cam;
    cam.fx = cam.fy = 420;
    cam.height_m = 0.055;
    FloorSampler s(cam, 640, 480);
    assert_true(s.ok());
    assert_true(s.grid().cells >= 100 && s.grid().cells <= 120);  // 480 / 4, less the border
    assert_float_equal(s.grid().resolution_m, 4 * 0.055 / 420, 1e-12);
    // A uniform frame gives a uniform floor image; one bright column moves
    // into the image's side the mounting says (image right = robot right).
    std::vector<uint8_t> px(640 * 480, 50);
    for (int y = 0; y < 480; ++y)
        for (int x = 480; x < 640; ++x)
            px[y * 640 + x] = 250;
    FloorImage img = s.make_image();
    s.sample(vo::ImageView{px.data(), 640, 480, 640}, img);
    const int n = s.grid().cells;
    assert_int_equal(img.pixels[n / 2 * n], 50);           // left edge: dark
    assert_int_equal(img.pixels[n / 2 * n + n - 1], 250);  // right edge: the bright band
    // On random pixels the box sums agree with the plain loops bit for bit.
    std::mt19937 rng(4);
    for (uint8_t& p : px)
        p = static_cast<uint8_t>(rng());
    FloorImage ref = s.make_image();
    s.sample(vo::ImageView{px.data(), 640, 480, 640}, img);
    s.sample_reference(vo::ImageView{px.data(), 640, 480, 640}, ref.pixels.data());
    assert_true(img.pixels == ref.pixels);
    size_t spread = 0;  // and they are not all alike
    for (uint8_t v : img.pixels)
        spread += v < 100 || v > 155;
    assert_true(spread > 0);
}

// From a prediction 3 mm and 2 deg off, the matcher finds the true relative
// pose to a few hundredths of a millimetre, under a 30 % change of light.
static void test_match_recovers_relative_pose(void**) {
    const FloorGrid g = test_grid();
    const Floor f;
    FloorMatcher m(g, MatchParams{});
    const Se2 key{0.010, 0.004, 0.3}, cur{0.013, 0.001, 0.3 + 4 * kDeg};
    const FloorImage ki = view(g, f, key), ci = view(g, f, cur, 1.3);
    const Se2 truth = between(key, cur);
    const Se2 pred{truth.x + 0.002, truth.y - 0.002, truth.yaw + 2 * kDeg};
    const MatchResult r = m.match(ki, ci, pred);
    std::printf("# match %s zncc %.3f distinctness %.2f: error %.4f mm, %.4f deg\n",
                match_status_name(r.status), r.zncc, r.distinctness,
                1e3 * std::hypot(r.key_from_current.x - truth.x, r.key_from_current.y - truth.y),
                (r.key_from_current.yaw - truth.yaw) / kDeg);
    assert_true(r.ok());
    assert_true(std::hypot(r.key_from_current.x - truth.x, r.key_from_current.y - truth.y) < 3e-5);
    assert_true(std::fabs(r.key_from_current.yaw - truth.yaw) < 0.05 * kDeg);
}

// The sampler leaves out the cells under what the fixed-pattern map flags
// (a bright spot fixed in the image, the floor moving under it), the box
// sums still agreeing with the plain loops; without the map nothing is out.
static void test_sampler_masks_fixed_pattern(void**) {
    CameraGeometry cam;
    cam.fx = cam.fy = 420;
    cam.height_m = 0.055;
    cam.cx = 320, cam.cy = 240;
    FloorSampler s(cam, 640, 480);
    assert_true(s.ok());
    vo::FixedPatternParams fp;
    fp.frames = 16;
    vo::FixedPatternMap fixed(fp, 320, 240);
    std::mt19937 rng(9);
    std::vector<uint8_t> px(640 * 480), half(320 * 240);
    auto frame = [&]() {  // a random floor, the spot at full-res (192..256, 96..160)
        for (int y = 0; y < 480; ++y)
            for (int x = 0; x < 640; ++x) {
                const int spot = x >= 192 && x < 256 && y >= 96 && y < 160 ? 90 : 0;
                px[y * 640 + x] =
                    static_cast<uint8_t>(std::min<uint32_t>(255u, 60 + rng() % 100 + spot));
            }
        for (int y = 0; y < 240; ++y)
            for (int x = 0; x < 320; ++x)
                half[y * 320 + x] = px[2 * y * 640 + 2 * x];
    };
    for (int i = 0; i < 32; ++i) {
        frame();
        fixed.update(vo::ImageView{half.data(), 320, 240, 320}, 2.0);
    }
    assert_true(fixed.ready());
    assert_true(fixed.flagged() > 0);
    frame();
    const vo::ImageView grey{px.data(), 640, 480, 640};
    FloorImage img = s.make_image(), ref = s.make_image(), plain = s.make_image();
    s.sample(grey, img, &fixed);
    s.sample_reference(grey, ref.pixels.data(), &fixed);
    s.sample(grey, plain);
    assert_true(img.pixels == ref.pixels);
    size_t masked = 0, plain_masked = 0;
    for (size_t i = 0; i < img.pixels.size(); ++i) {
        masked += img.pixels[i] == kMaskedCell;
        plain_masked += plain.pixels[i] == kMaskedCell;
        if (img.pixels[i] != kMaskedCell) assert_int_equal(img.pixels[i], plain.pixels[i]);
    }
    std::printf("# masked %zu of %zu cells\n", masked, img.pixels.size());
    // The cells excluded() names, by the precomputed pattern cells (the
    // pattern map's default cells) and without them (finer cells).
    vo::FixedPatternParams fine = fp;
    fine.cell = 8;
    vo::FixedPatternMap fixed8(fine, 320, 240);
    for (int i = 0; i < 32; ++i) {
        frame();
        fixed8.update(vo::ImageView{half.data(), 320, 240, 320}, 2.0);
    }
    FloorImage img8 = s.make_image();
    s.sample(grey, img8, &fixed8);
    assert_true(fixed8.flagged() > 0);
    for (size_t i = 0; i < img.pixels.size(); ++i) {
        double X, Y, u, v;
        s.grid().to_floor(static_cast<double>(i % s.grid().cells),
                          static_cast<double>(i / s.grid().cells), X, Y);
        floor_to_pixel(cam, X, Y, u, v);
        const int x0 = static_cast<int>(std::lround(u - 2)),
                  y0 = static_cast<int>(std::lround(v - 2));
        assert_int_equal(img.pixels[i] == kMaskedCell, fixed.excluded(x0, y0, x0 + 4, y0 + 4));
        assert_int_equal(img8.pixels[i] == kMaskedCell, fixed8.excluded(x0, y0, x0 + 4, y0 + 4));
    }
    assert_int_equal(plain_masked, 0);
    assert_true(masked >= 16 * 16 && masked < img.pixels.size() / 4);
    // The spot's centre, full-res (224, 128), lies in a masked cell.
    double X, Y, c, r;
    pixel_to_floor(cam, 224, 128, X, Y);
    s.grid().to_cell(X, Y, c, r);
    const int n = s.grid().cells;
    assert_int_equal(img.pixels[std::lround(r) * n + std::lround(c)], kMaskedCell);
}

// A glare fixed in the image (a bright blob at the same cells of both
// views) pulls the match towards no motion; with its cells masked the true
// relative pose is found again.
static void test_match_ignores_masked_glare(void**) {
    const FloorGrid g = test_grid();
    const Floor f;
    FloorMatcher m(g, MatchParams{});
    const Se2 key{0.020, 0.004, 0.3}, cur{0.0235, 0.002, 0.3 + 1 * kDeg};
    FloorImage ki = view(g, f, key, 0.7), ci = view(g, f, cur, 0.7);
    const Se2 truth = between(key, cur);
    const Se2 pred{truth.x + 0.0015, truth.y - 0.0015, truth.yaw};
    const int n = g.cells;
    auto glare = [&](FloorImage& img, bool mask) {
        for (int r = 0; r < n; ++r)
            for (int c = 0; c < n; ++c) {
                const double d2 = (r - 40.0) * (r - 40.0) + (c - 55.0) * (c - 55.0);
                const double add = 160 * std::exp(-d2 / (2 * 14.0 * 14.0));
                uint8_t& p = img.pixels[r * n + c];
                if (mask && add > 4)
                    p = kMaskedCell;
                else
                    p = static_cast<uint8_t>(std::min(255.0, p + add));
            }
    };
    auto error_mm = [&](const MatchResult& r) {
        return 1e3 * std::hypot(r.key_from_current.x - truth.x, r.key_from_current.y - truth.y);
    };
    FloorImage kg = ki, cg = ci;
    glare(kg, false);
    glare(cg, false);
    const MatchResult bare = m.match(kg, cg, pred);
    glare(ki, true);
    glare(ci, true);
    const MatchResult masked = m.match(ki, ci, pred);
    std::printf("# glare: %s zncc %.3f error %.3f mm; masked: %s zncc %.3f error %.4f mm\n",
                match_status_name(bare.status), bare.zncc, error_mm(bare),
                match_status_name(masked.status), masked.zncc, error_mm(masked));
    assert_false(bare.ok() && error_mm(bare) < 0.05);
    assert_true(masked.ok());
    assert_true(error_mm(masked) < 0.03);
    assert_true(std::fabs(masked.key_from_current.yaw - truth.yaw) < 0.05 * kDeg);
}

// A keyframe kept at 4 bits a cell: half the bytes, its masked cells kept, and the matcher finds
// the same pose on it.
static void test_packed_keyframe_matches(void**) {
    const FloorGrid g = test_grid();
    const Floor f;
    const Se2 key{0.010, 0.004, 0.3}, cur{0.013, 0.001, 0.3 + 4 * kDeg};
    FloorImage ki = view(g, f, key, 1.0, 3);
    const FloorImage ci = view(g, f, cur, 1.3, 3);
    ki.pixels[5] = kMaskedCell;
    PackedFloor packed;
    pack_floor(ki, packed);
    assert_int_equal(packed.bytes(), ki.pixels.size() / 2 + 2);
    FloorImage back;
    back.pixels.assign(ki.pixels.size(), 7);
    unpack_floor(packed, back);
    assert_int_equal(back.pixels[5], kMaskedCell);
    ki.pixels[5] = back.pixels[5] = 100;  // compare the floor itself
    const double self = zncc_at(g, ki, back, Se2{});
    std::printf("# packed: %zu of %zu bytes, ZNCC with the original %.4f\n", packed.bytes(),
                ki.pixels.size(), self);
    assert_true(self > 0.99);
    FloorMatcher m(g, MatchParams{});
    const Se2 truth = between(key, cur);
    const Se2 pred{truth.x + 0.002, truth.y - 0.002, truth.yaw + 2 * kDeg};
    const MatchResult r = m.match(back, ci, pred);
    assert_true(r.ok());
    assert_true(std::hypot(r.key_from_current.x - truth.x, r.key_from_current.y - truth.y) < 3e-5);
}

// Unrelated floors (the same texture elsewhere) are never accepted, and a
// floor repeating within the search is recognized as such.
static void test_match_refuses_wrong_floors(void**) {
    const FloorGrid g = test_grid();
    FloorMatcher m(g, MatchParams{});
    const Floor f;
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> place(-1.0, 1.0), turn(-M_PI, M_PI);
    int accepted = 0;
    for (int i = 0; i < 40; ++i) {
        const Se2 a{place(rng), place(rng), turn(rng)}, b{place(rng), place(rng), turn(rng)};
        if (m.match(view(g, f, a), view(g, f, b), Se2{0.001, 0, 0}).ok()) ++accepted;
    }
    assert_int_equal(accepted, 0);
    // A floor repeating every 3.2 mm looks like itself a period away: such
    // a keyframe is never matched. The random floor does not.
    Floor tiles;
    tiles.period_m = 0.0032;
    const double tiled = m.self_similarity(view(g, tiles, Se2{0.01, 0.02, 0.3}));
    const double random = m.self_similarity(view(g, f, Se2{0.01, 0.02, 0.3}));
    std::printf("# self-similarity: tiles %.3f, random floor %.3f\n", tiled, random);
    assert_true(tiled > MatchParams{}.max_self_similarity);
    assert_true(random < 0.5);
}

// A square loop of 40 nodes whose odometry reads its turns 1 deg short: one
// closure from the last node to the first brings the end back.
static void test_pose_graph_closes_a_loop(void**) {
    PoseGraph g;
    Se2 odom;
    g.add_node(odom, true);
    std::vector<Se2> truth{Se2{}};
    Se2 t;
    for (int i = 1; i <= 40; ++i) {
        const bool corner = i % 10 == 0;
        const Se2 step_true{0.01, 0, corner ? M_PI / 2 : 0};
        const Se2 step_odom{0.01, 0, corner ? M_PI / 2 - kDeg : 0};
        t = compose(t, step_true);
        odom = compose(odom, step_odom);
        g.add_node(odom);
        g.add_edge(
            GraphEdge{static_cast<size_t>(i - 1), static_cast<size_t>(i), step_odom, 1e-4, 1e-3});
    }
    const double before = std::hypot(g.node(40).x - t.x, g.node(40).y - t.y);
    g.add_edge(GraphEdge{0, 40, t, 1e-5, 1e-4});  // the closure: node 40 is where node 0 is
    assert_true(g.optimize() >= 0);
    const double after = std::hypot(g.node(40).x - t.x, g.node(40).y - t.y);
    std::printf("# loop end %.3f mm off before, %.4f mm after\n", 1e3 * before, 1e3 * after);
    assert_true(before > 1e-3);
    assert_true(after < 2e-5);
    assert_true(g.node(0).x == 0 && g.node(0).y == 0 && g.node(0).yaw == 0);
}

// Two laps of a 6 cm square over the random floor with odometry that reads
// 0.2 % long and turns 0.5 deg short: the map closes on the first lap's
// keyframes and holds the second lap's corrected poses to a fraction of a
// millimetre, where the odometry drifts by millimetres. (A scale error of
// the odometry is no loop error - a scaled square closes - so the map keeps
// it: 0.2 % of the 42 mm to the far corner.)
static void test_map_corrects_the_second_lap(void**) {
    const FloorGrid g = test_grid();
    const Floor f;
    FloorMapParams p;
    p.recent_s = 2.0;
    FloorMap fm(g, p);
    Se2 truth, odom;
    double worst_odom = 0, worst_map = 0;
    int64_t t_ns = 0;
    for (int lap = 0; lap < 2; ++lap)
        for (int side = 0; side < 4; ++side)
            for (int k = 0; k < 15; ++k) {  // 4 mm steps, 60 mm sides
                const bool corner = k == 14;
                truth = compose(truth, Se2{0.004, 0, corner ? M_PI / 2 : 0});
                odom = compose(odom, Se2{0.004008, 0, corner ? M_PI / 2 - 0.5 * kDeg : 0});
                t_ns += 100000000;
                fm.add(t_ns, odom, view(g, f, truth));
                if (lap == 1) {
                    const Se2 mapped = compose(fm.correction(), odom);
                    worst_odom =
                        std::max(worst_odom, std::hypot(odom.x - truth.x, odom.y - truth.y));
                    if (side > 0)
                        worst_map =
                            std::max(worst_map, std::hypot(mapped.x - truth.x, mapped.y - truth.y));
                }
            }
    const MapStats& s = fm.stats();
    std::printf(
        "# lap 2: odometry %.2f mm, map %.3f mm off; %llu attempts, %llu accepted, %zu keyframes\n",
        1e3 * worst_odom, 1e3 * worst_map, static_cast<unsigned long long>(s.attempts),
        static_cast<unsigned long long>(s.accepted), s.keyframes);
    assert_true(worst_odom > 1.5e-3);
    assert_true(worst_map < 5e-4);
    assert_true(s.accepted > 20);
    assert_true(s.keyframes < 40);  // the second lap adds none: the floor is mapped
}

// The same two laps on a floor that repeats every 3.2 mm, the odometry
// drifting 2.4 mm over the first lap (beyond half a period: the nearest
// peak at the return is the wrong tile): no closure may land on it, so the
// map pose is never worse than the odometry by more than a fraction of a
// millimetre (it is refused, or right).
static void test_map_takes_no_wrong_tile(void**) {
    const FloorGrid g = test_grid();
    Floor tiles;
    tiles.period_m = 0.0032;
    FloorMapParams p;
    p.recent_s = 2.0;
    FloorMap fm(g, p);
    Se2 truth, odom;
    double worst_gain = -1;  // map error - odometry error, mm
    int64_t t_ns = 0;
    for (int lap = 0; lap < 2; ++lap)
        for (int side = 0; side < 4; ++side)
            for (int k = 0; k < 15; ++k) {
                truth = compose(truth, Se2{0.004, 0, k == 14 ? M_PI / 2 : 0});
                odom = compose(odom, Se2{0.00401, 0, k == 14 ? M_PI / 2 - 0.5 * kDeg : 0});
                t_ns += 100000000;
                fm.add(t_ns, odom, view(g, tiles, truth));
                const Se2 mapped = compose(fm.correction(), odom);
                const double eo = std::hypot(odom.x - truth.x, odom.y - truth.y);
                const double em = std::hypot(mapped.x - truth.x, mapped.y - truth.y);
                worst_gain = std::max(worst_gain, 1e3 * (em - eo));
            }
    std::printf(
        "# tiles: %llu keyframes repeating, %llu attempts, %llu accepted (%llu by the "
        "prediction); map worse than odometry by at most %.3f mm\n",
        static_cast<unsigned long long>(fm.stats().repetitive),
        static_cast<unsigned long long>(fm.stats().attempts),
        static_cast<unsigned long long>(fm.stats().accepted),
        static_cast<unsigned long long>(fm.stats().by_prediction), worst_gain);
    assert_true(fm.stats().repetitive > 0);
    assert_true(worst_gain < 0.3);
}

// Keyframes 8 mm apart along a line; the robot somewhere between two of
// them, turned any way: the best coarse hypothesis puts it within a coarse
// cell and a yaw step of the truth, whatever the turn. On another floor no
// hypothesis scores like that.
static void test_relocalizer_finds_any_yaw(void**) {
    const FloorGrid g = test_grid();
    const Floor f;
    Floor other;
    other.seed = 7;
    FloorRelocalizer rel(g, RelocalizeParams{});
    assert_true(rel.usable());
    std::vector<Se2> poses;
    for (int k = 0; k < 8; ++k) {
        poses.push_back(Se2{0.008 * k, 0.002 * k, 0.3});
        rel.add(view(g, f, poses.back(), 1.0, 3));
    }
    double worst_m = 0, worst_deg = 0, best_other = -1;
    for (int trial = 0; trial < 6; ++trial) {
        const double yaw = -2.9 + 1.13 * trial;  // round the circle
        const Se2 truth{0.021 + 0.0007 * trial, 0.0035 - 0.0009 * trial, yaw};
        RelocalizeHypothesis h[4];
        const size_t n = rel.search(view(g, f, truth, 1.2, 3), poses.data(), nullptr, h, 4);
        assert_true(n >= 1);
        const Se2 at = compose(poses[h[0].keyframe], h[0].key_from_current);
        worst_m = std::max(worst_m, std::hypot(at.x - truth.x, at.y - truth.y));
        worst_deg = std::max(worst_deg, std::fabs(std::remainder(at.yaw - yaw, 2 * M_PI)) / kDeg);
        const size_t m = rel.search(view(g, other, truth, 1.0, 3), poses.data(), nullptr, h, 4);
        if (m > 0) best_other = std::max(best_other, h[0].score);
    }
    std::printf(
        "# relocalizer: %zu yaws x %zu samples; worst %.2f mm, %.2f deg; best score on "
        "another floor %.3f\n",
        rel.yaws(), rel.samples(), 1e3 * worst_m, worst_deg, best_other);
    assert_true(worst_m < 1.5e-3);  // within a 2 mm coarse cell
    assert_true(worst_deg < 3.0);   // within the fine matcher's yaw span
    assert_true(best_other < 0.5);
}

// Laps of a square mapped, then the robot put down half-way along a side,
// turned and with its odometry starting from zero: the map finds it within
// a few frames and follows it to a fraction of a millimetre; on a floor the
// map has never seen it never claims to be localized.
FloorMap mapped_square(const FloorGrid& g, const Floor& f, const FloorMapParams& p) {
    FloorMap teach(g, p);
    Se2 truth;
    int64_t t_ns = 0;
    for (int side = 0; side < 4; ++side)
        for (int k = 0; k < 15; ++k) {
            truth = compose(truth, Se2{0.004, 0, k == 14 ? M_PI / 2 : 0});
            teach.add(t_ns += 100000000, truth, view(g, f, truth, 1.0, 3));
        }
    FloorMap repeat(g, p);
    for (size_t k = 0; k < teach.keyframes().size(); ++k)
        repeat.add_fixed_keyframe(INT64_MIN / 4, teach.graph().node(teach.keyframes()[k].node),
                                  FloorImage{teach.key_image(k)});
    assert_true(repeat.set_lost());
    return repeat;
}

static void test_map_relocalizes_from_unknown_start(void**) {
    const FloorGrid g = test_grid();
    const Floor f;
    FloorMapParams p;
    Floor seed11;
    seed11.seed = 11;
    const Floor& stranger = seed11;
    for (const Floor* floor : {&f, &stranger}) {
        FloorMap fm = mapped_square(g, f, p);
        assert_false(fm.localized());
        const Se2 start{0.060 - 0.0013, 0.030 + 0.0021, M_PI / 2};  // on side 2, a little off
        Se2 truth = start, odom;
        int frames_to_localize = -1;
        double worst = 0;
        for (int k = 0; k < 20; ++k) {
            const Se2 step{0.004, 0, k == 7 ? M_PI / 2 : 0};
            truth = compose(truth, step);
            odom = compose(odom, Se2{step.x * 1.002, 0, step.yaw});
            fm.add(int64_t{1000000000} + k * int64_t{100000000}, odom,
                   view(g, *floor, truth, 0.9, 3));
            if (!fm.localized()) continue;
            if (frames_to_localize < 0) frames_to_localize = k + 1;
            const Se2 m = compose(fm.correction(), odom);
            worst = std::max(worst, std::hypot(m.x - truth.x, m.y - truth.y));
        }
        const MapStats& s = fm.stats();
        std::printf(
            "# unknown start (%s): localized after %d frames, %llu searches, %llu found, "
            "%llu refuted; then within %.3f mm\n",
            floor == &f ? "mapped floor" : "a stranger floor", frames_to_localize,
            static_cast<unsigned long long>(s.searches), static_cast<unsigned long long>(s.found),
            static_cast<unsigned long long>(s.refuted), 1e3 * worst);
        if (floor == &f) {
            assert_true(frames_to_localize > 0 && frames_to_localize <= 6);
            assert_int_equal(s.localized, 1);
            assert_true(worst < 3e-4);
        } else {
            assert_int_equal(frames_to_localize, -1);
            assert_int_equal(s.localized, 0);
            assert_int_equal(s.searches, 20);
            assert_int_equal(s.nodes, 0);  // lost: nothing added to the graph
        }
    }
}

// An index of a thousand keyframes; the robot put down near one of them,
// turned any way: a keyframe under it (within 6 mm) is among the few
// candidates, most often the first. A floor the map never saw is
// nevertheless given candidates, some scoring above true ones: the index
// ranks, it never decides.
static void test_index_finds_the_keyframe_among_many(void**) {
    const FloorGrid g = test_grid();
    const Floor f;
    Floor stranger;
    stranger.seed = 23;
    FloorIndex index(g, IndexParams{});
    assert_true(index.usable());
    const std::vector<Se2> poses = mapped_lines(8, 1.0);
    FloorDescriptor d;
    for (const Se2& p : poses) {
        index.describe(view(g, f, p, 1.0, 2), d);
        index.add(d);
    }
    assert_int_equal(index.size(), poses.size());
    assert_int_equal(index.bytes(), poses.size() * kDescriptorBytes);
    std::mt19937 rng(4);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    IndexCandidate c[12];
    int found = 0, first = 0;
    const int trials = 24;
    int32_t worst_true = INT32_MAX, best_stranger = INT32_MIN;
    for (int t = 0; t < trials; ++t) {
        const size_t k = static_cast<size_t>(unit(rng) * poses.size()) % poses.size();
        const Se2 at = compose(poses[k], Se2{0.008 * (unit(rng) - 0.5), 0.004 * (unit(rng) - 0.5),
                                             2 * M_PI * unit(rng)});
        const size_t n = index.search(view(g, f, at, 1.1, 2), nullptr, c, 12);
        assert_int_equal(n, 12);
        for (size_t i = 0; i + 1 < n; ++i)
            assert_true(c[i].score >= c[i + 1].score);
        for (size_t i = 0; i < n; ++i)
            if (std::hypot(poses[c[i].keyframe].x - at.x, poses[c[i].keyframe].y - at.y) < 0.006) {
                ++found, first += i == 0;
                worst_true = std::min(worst_true, c[i].score);
                break;
            }
        index.search(view(g, stranger, at, 1.0, 2), nullptr, c, 12);
        best_stranger = std::max(best_stranger, c[0].score);
    }
    std::printf(
        "# index: %zu keyframes, %zu bytes; the keyframe under the robot among 12 candidates "
        "%d of %d (first %d); its worst score %d, a stranger floor's best %d\n",
        index.size(), index.bytes(), found, trials, first, worst_true, best_stranger);
    assert_true(found >= trials * 5 / 6);  // the next frame searches again
    assert_true(first >= trials * 3 / 4);
}

// A saved map reads back bit for bit; a truncated, corrupted, foreign or
// newer file is refused with the reason.
static void test_map_file_round_trip_and_refusals(void**) {
    const test::TempDir dir;
    SavedMap m;
    m.grid = test_grid();
    const Floor f;
    for (int i = 0; i < 3; ++i) {
        m.keyframes.push_back(SavedKeyframe{1000 + i, Se2{0.01 * i, -0.002 * i, 0.1 * i}, {}});
        pack_floor(view(m.grid, f, Se2{0.01 * i, 0, 0}), m.keyframes.back().image);
    }
    std::string error;
    const std::string path = dir.file("floor.map");
    assert_int_equal(save_map(path, m, error), 0);
    SavedMap back;
    assert_int_equal(load_map(path, back, error), 0);
    assert_int_equal(back.grid.cells, m.grid.cells);
    assert_int_equal(back.keyframes.size(), 3);
    assert_true(back.keyframes[2].pose.yaw == m.keyframes[2].pose.yaw);
    assert_true(back.keyframes[2].t_ns == 1002);
    assert_true(back.keyframes[1].image.codes == m.keyframes[1].image.codes);
    assert_true(back.keyframes[1].image.hi == m.keyframes[1].image.hi);
    assert_true(grid_mismatch(back.grid, m.grid).empty());
    FloorGrid other = m.grid;
    other.resolution_m *= 1.1;
    assert_true(test::contains(grid_mismatch(m.grid, other), "another camera geometry"));

    // Flip one byte of an image, cut the tail, change the version.
    FILE* fp = std::fopen(path.c_str(), "rb");
    std::string bytes;
    for (int c; (c = std::fgetc(fp)) != EOF;)
        bytes.push_back(static_cast<char>(c));
    std::fclose(fp);
    auto refused = [&](const std::string& content, const char* why) {
        dir.write("bad.map", content);
        SavedMap out;
        std::string e;
        const bool ok = load_map(dir.file("bad.map"), out, e) == -1 && test::contains(e, why);
        if (!ok) std::printf("# wanted '%s', got '%s'\n", why, e.c_str());
        return ok;
    };
    std::string flipped = bytes;
    flipped[200] = static_cast<char>(flipped[200] ^ 0x10);
    assert_true(refused(flipped, "checksum mismatch"));
    assert_true(refused(bytes.substr(0, bytes.size() / 2), "checksum mismatch"));
    assert_true(refused("not a map at all", "no SUELOMAP header"));
    assert_true(refused("", "no SUELOMAP header"));
    assert_true(refused("SUELOMAP", "truncated"));
    SavedMap none;
    assert_int_equal(load_map(dir.file("missing.map"), none, error), -1);
    assert_true(test::contains(error, "No such file"));
    // Not a regular file (/dev/zero would be read forever), a directory;
    // more keyframes than allowed; a pose no robot reaches.
    assert_int_equal(load_map("/dev/zero", none, error), -1);
    assert_true(test::contains(error, "/dev/zero: not a regular file"));
    assert_int_equal(load_map(dir.file(""), none, error), -1);
    assert_true(test::contains(error, "not a regular file"));
    assert_int_equal(load_map(path, none, error, 2), -1);
    assert_true(test::contains(error, "3 keyframes, more than the 2 allowed"));
    SavedMap far = m;
    far.keyframes[1].pose.x = 1e300;
    assert_int_equal(save_map(path, far, error), 0);
    assert_int_equal(load_map(path, none, error), -1);
    assert_true(test::contains(error, "a keyframe pose is implausible"));
    // Saving never writes through a symlink at the temporary's path.
    dir.write("victim.txt", "keep me");
    assert_int_equal(symlink(dir.file("victim.txt").c_str(), (path + ".tmp").c_str()), 0);
    assert_int_equal(save_map(path, m, error), 0);
    assert_true(test::read_file(dir.file("victim.txt")) == "keep me");
    assert_int_equal(load_map(path, back, error), 0);
}

// A version 1 map (grey bytes) is still read, its keyframes packed as the
// map keeps them, and saved back as version 3 at half the bytes; a newer
// version is refused with the versions this suelo reads.
static void test_map_file_reads_version_1(void**) {
    const test::TempDir dir;
    const FloorGrid g = test_grid();
    const Floor f;
    const std::vector<FloorImage> images = {view(g, f, Se2{}), view(g, f, Se2{0.01, 0, 0})};
    dir.write("v1.map", old_map_file(g, images));
    SavedMap m;
    std::string error;
    assert_int_equal(load_map(dir.file("v1.map"), m, error), 0);
    assert_int_equal(m.keyframes.size(), 2);
    PackedFloor want;
    pack_floor(images[1], want);
    assert_true(m.keyframes[1].image.codes == want.codes);
    assert_int_equal(m.keyframes[1].t_ns, 1001);
    assert_int_equal(save_map(dir.file("v2.map"), m, error), 0);
    const size_t v1 = old_map_file(g, images).size(),
                 v2 = test::read_file(dir.file("v2.map")).size();
    std::printf("# map file: version 1 %zu bytes, version 3 %zu\n", v1, v2);
    assert_true(v2 < v1 * 6 / 10);
    SavedMap back;
    assert_int_equal(load_map(dir.file("v2.map"), back, error), 0);
    assert_true(back.keyframes[0].image.codes == m.keyframes[0].image.codes);
    dir.write("v4.map", old_map_file(g, images, 4));
    assert_int_equal(load_map(dir.file("v4.map"), back, error), -1);
    assert_true(test::contains(error, "map file version 4, this suelo reads versions 1 to 3"));
}

// A version 2 map (no descriptors) is read; the map works its descriptors
// out as it takes the keyframes in, the same as a keyframe made now, and
// saved as version 3 they are read back with it, not worked out again.
static void test_map_file_reads_version_2(void**) {
    const test::TempDir dir;
    const FloorGrid g = test_grid();
    const Floor f;
    std::vector<PackedFloor> images(3);
    for (size_t i = 0; i < images.size(); ++i)
        pack_floor(view(g, f, Se2{0.008 * i, 0, 0.2}), images[i]);
    dir.write("v2.map", v2_map_file(g, images));
    SavedMap m;
    std::string error;
    assert_int_equal(load_map(dir.file("v2.map"), m, error), 0);
    assert_int_equal(m.keyframes.size(), 3);
    assert_false(m.keyframes[2].described);
    assert_true(m.keyframes[2].image.codes == images[2].codes);
    FloorMap fm(g, FloorMapParams{});
    for (const SavedKeyframe& k : m.keyframes)
        fm.add_fixed_keyframe(k.t_ns, k.pose, k.image);
    FloorIndex index(g, IndexParams{});
    FloorImage unpacked{std::vector<uint8_t>(g.cells * g.cells)};
    FloorDescriptor want;
    unpack_floor(images[2], unpacked);
    index.describe(unpacked, want);
    assert_true(fm.keyframes()[2].descriptor == want);
    assert_int_equal(fm.stats().index_bytes, 3 * kDescriptorBytes);
    for (size_t i = 0; i < 3; ++i) {
        m.keyframes[i].described = true;
        m.keyframes[i].descriptor = fm.keyframes()[i].descriptor;
    }
    m.keyframes[1].repetitive = true;
    assert_int_equal(save_map(dir.file("v3.map"), m, error), 0);
    SavedMap back;
    assert_int_equal(load_map(dir.file("v3.map"), back, error), 0);
    assert_true(back.keyframes[2].described);
    assert_true(back.keyframes[2].descriptor == want);
    assert_true(back.keyframes[1].repetitive && !back.keyframes[0].repetitive);
    FloorMap again(g, FloorMapParams{});
    for (const SavedKeyframe& k : back.keyframes)
        again.add_fixed_keyframe(k.t_ns, k.pose, k.image, k.descriptor, k.repetitive);
    assert_true(again.keyframes()[2].descriptor == want);
    assert_int_equal(again.stats().repetitive, 1);
    // A component beyond the scan's range, a flag this suelo does not know.
    back.keyframes[0].descriptor[5] = kDescriptorMax + 1;
    assert_int_equal(save_map(dir.file("bad.map"), back, error), 0);
    assert_int_equal(load_map(dir.file("bad.map"), m, error), -1);
    assert_true(test::contains(error, "a keyframe's flags or descriptor out of range"));
    std::string bytes = test::read_file(dir.file("v3.map"));
    const size_t flags = 8 + 4 + 4 + 24 + 4 + 32 + 2 + (g.cells * g.cells + 1) / 2;
    bytes[flags] = 4;
    const uint32_t crc = static_cast<uint32_t>(crc32(
        crc32(0L, Z_NULL, 0), reinterpret_cast<const Bytef*>(bytes.data()), bytes.size() - 4));
    std::memcpy(&bytes[bytes.size() - 4], &crc, 4);
    dir.write("flags.map", bytes);
    assert_int_equal(load_map(dir.file("flags.map"), m, error), -1);
    assert_true(test::contains(error, "a keyframe's flags or descriptor out of range"));
}

// A map of eight lines of a metre (a thousand keyframes), the robot put
// down on one of them, turned: the index shortlists, the verification
// confirms, localized within a few frames to a fraction of a millimetre.
// On a floor the map never saw, the index still shortlists keyframes: none
// verifies, and the robot is never localized.
static void test_map_localizes_among_many_keyframes(void**) {
    const FloorGrid g = test_grid();
    const Floor f;
    Floor stranger;
    stranger.seed = 29;
    const std::vector<Se2> poses = mapped_lines(8, 1.0);
    FloorIndex index(g, IndexParams{});
    FloorMap proto(g, FloorMapParams{});
    FloorDescriptor d;
    for (const Se2& p : poses) {
        const FloorImage img = view(g, f, p, 1.0, 2);
        PackedFloor packed;
        pack_floor(img, packed);
        FloorImage kept{img};
        unpack_floor(packed, kept);
        index.describe(kept, d);
        proto.add_fixed_keyframe(INT64_MIN / 4, p, packed, d, false);
    }
    assert_true(proto.set_lost());
    const Floor* floors[] = {&f, &stranger};
    for (const Floor* floor : floors) {
        FloorMap fm = proto;
        const Se2 start{0.4123, 0.5 - 0.0017, 2.1};  // line 5, a little off, turned
        Se2 odom;
        int localized_at = -1;
        double worst = 0;
        for (int k = 0; k < 12; ++k) {
            const Se2 truth = compose(start, Se2{0.004 * k, 0, 0});
            odom = Se2{0.004 * k * 1.002, 0, 0};
            fm.add(int64_t{1000000000} + k * int64_t{100000000}, odom,
                   view(g, *floor, truth, 0.95, 2));
            if (!fm.localized()) continue;
            if (localized_at < 0) localized_at = k + 1;
            const Se2 m = compose(fm.correction(), odom);
            worst = std::max(worst, std::hypot(m.x - truth.x, m.y - truth.y));
        }
        const MapStats& s = fm.stats();
        std::printf(
            "# %zu keyframes (%s): localized after %d frames, %llu searches, %llu found; within "
            "%.3f mm\n",
            poses.size(), floor == &f ? "mapped floor" : "a stranger floor", localized_at,
            static_cast<unsigned long long>(s.searches), static_cast<unsigned long long>(s.found),
            1e3 * worst);
        if (floor == &f) {
            assert_true(localized_at > 0 && localized_at <= 8);
            assert_true(worst < 3e-4);
        } else {
            assert_int_equal(localized_at, -1);
            assert_int_equal(s.found, 0);
            assert_int_equal(s.searches, 12);
        }
    }
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sampler_grid_fits_the_camera),
        cmocka_unit_test(test_match_recovers_relative_pose),
        cmocka_unit_test(test_match_refuses_wrong_floors),
        cmocka_unit_test(test_sampler_masks_fixed_pattern),
        cmocka_unit_test(test_match_ignores_masked_glare),
        cmocka_unit_test(test_packed_keyframe_matches),
        cmocka_unit_test(test_pose_graph_closes_a_loop),
        cmocka_unit_test(test_map_corrects_the_second_lap),
        cmocka_unit_test(test_map_takes_no_wrong_tile),
        cmocka_unit_test(test_relocalizer_finds_any_yaw),
        cmocka_unit_test(test_index_finds_the_keyframe_among_many),
        cmocka_unit_test(test_map_relocalizes_from_unknown_start),
        cmocka_unit_test(test_map_file_round_trip_and_refusals),
        cmocka_unit_test(test_map_file_reads_version_1),
        cmocka_unit_test(test_map_file_reads_version_2),
        cmocka_unit_test(test_map_localizes_among_many_keyframes),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
