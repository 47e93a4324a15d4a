// The floor mosaic (mosaic/, suelo mosaic): frames of the procedural floor
// stitched by their true poses overlap to within a few grey levels, a wrong
// pose (a shift, a mirrored turn, an ignored tilt) does not; exposure steps
// and vignetting are compensated; the command's PNG has the size of the
// trajectory's extent, the trajectories drawn and where it lies on the floor
// in its text chunk; bad inputs are refused with the reason.
#include <sys/stat.h>

#include <png.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "app/laptop/mosaic_runner.h"
#include "firmware/config/config.h"
#include "mosaic/floor_mosaic.h"
#include "mosaic/pose_track.h"
#include "tests/support/cmocka.h"
#include "tests/support/dataset.h"
#include "tests/support/render.h"
#include "tests/support/util.h"

using namespace suelo;
using mosaic::RobotPose;

namespace {

// A small camera over the procedural floor: 160 x 120, 0.1 mm a pixel.
struct Scene {
    CameraGeometry cam = test::pinhole(160, 120, 400, 0.04);
    test::FloorTexture tex{7};
    std::vector<RobotPose> poses;
    Scene() {
        // 1.5 mm apart, turning 1 deg a frame, the chassis rocking.
        for (int k = 0; k < 12; ++k)
            poses.push_back(RobotPose{0.0015 * k, 0.0002 * k, 0.0175 * k, 0.004 * std::sin(k),
                                      0.005 * std::cos(k)});
    }
    // The frame seen from `pose`, with an exposure gain and, when asked, the
    // natural vignetting (1 + r^2)^-2.
    std::vector<uint8_t> frame(const RobotPose& pose, double gain = 1.0,
                               bool vignetting = false) const {
        vo::Image img(160, 120);
        test::render_view(tex, sim::Pose2{pose.x, pose.y, pose.yaw},
                          mosaic::tilted_camera(cam, pose.roll, pose.pitch), img);
        std::vector<uint8_t> out(img.data(), img.data() + 160 * 120);
        for (int v = 0; v < 120; ++v)
            for (int u = 0; u < 160; ++u) {
                const double xn = (u - cam.cx) / cam.fx, yn = (v - cam.cy) / cam.fy;
                const double g = gain * (vignetting ? std::pow(1 + xn * xn + yn * yn, -2) : 1);
                out[v * 160 + u] =
                    static_cast<uint8_t>(std::lround(std::min(255.0, out[v * 160 + u] * g)));
            }
        return out;
    }
    mosaic::MosaicGrid grid() const {
        mosaic::FloorBox box;
        for (const RobotPose& p : poses)
            box.add(mosaic::frame_footprint(cam, 160, 120, p));
        return mosaic::grid_covering(box, cam.metres_per_pixel());
    }
    std::vector<float> flat() const {
        std::vector<float> g(160 * 120);
        for (int v = 0; v < 120; ++v)
            for (int u = 0; u < 160; ++u) {
                const double xn = (u - cam.cx) / cam.fx, yn = (v - cam.cy) / cam.fy;
                g[v * 160 + u] = static_cast<float>(std::pow(1 + xn * xn + yn * yn, 2));
            }
        return g;
    }
};

// The largest residual of frames 1.. stitched at `stitch` (seen from `seen`).
double worst_residual(const Scene& s, const std::vector<RobotPose>& seen,
                      const std::vector<RobotPose>& stitch) {
    mosaic::FloorMosaic m(s.grid(), s.cam, 160, 120, {});
    double worst = 0;
    for (size_t k = 0; k < seen.size(); ++k) {
        const mosaic::FrameFit fit = m.add(s.frame(seen[k]).data(), stitch[k]);
        if (k > 0) {
            assert_true(fit.overlap > fit.samples / 2);  // 1.5 mm of a 12 x 16 mm view
            worst = std::max(worst, fit.residual);
        }
    }
    return worst;
}

}  // namespace

static void test_grid_and_poses_between_samples(void**) {
    mosaic::FloorBox box;
    box.add(-0.01, 0.02);
    box.add(0.03, -0.005);
    const mosaic::MosaicGrid g = mosaic::grid_covering(box, 0.001);
    assert_int_equal(g.height, 40 + 2);  // x: 40 mm, one pixel of margin each side
    assert_int_equal(g.width, 25 + 2);
    double col = 0, row = 0, x = 0, y = 0;
    g.to_pixel(0.03, 0.02, col, row);  // the box's far corner: up and left
    assert_float_equal(col, 0.5, 1e-9);
    assert_float_equal(row, 0.5, 1e-9);
    g.to_floor(col, row, x, y);
    assert_float_equal(x, 0.03, 1e-12);
    assert_float_equal(y, 0.02, 1e-12);
    // Between samples, the short way round in yaw; nothing past a gap or the ends.
    const std::vector<mosaic::StampedPose> track = {
        {0, RobotPose{0, 0, 3.0}}, {100, RobotPose{1, 2, -3.0}}, {10000, RobotPose{5, 5, 0}}};
    RobotPose p;
    assert_true(mosaic::pose_at(track, 50, 1000, p));
    assert_float_equal(p.x, 0.5, 1e-12);
    assert_float_equal(p.y, 1.0, 1e-12);
    assert_float_equal(p.yaw, 3.0 + 0.5 * (2 * M_PI - 6.0), 1e-12);
    assert_false(mosaic::pose_at(track, 5000, 1000, p));  // 9.9 us between the samples
    assert_false(mosaic::pose_at(track, -1, 1000, p));
    assert_false(mosaic::pose_at(track, 10001, 1000, p));
    // Another trajectory's pose carried into this one's frame.
    const RobotPose c =
        mosaic::carry(RobotPose{1, 0, M_PI / 2}, RobotPose{0, 0, 0}, RobotPose{1, 1, M_PI / 2});
    assert_float_equal(c.x, 1.0, 1e-12);  // 1 m ahead of `from` is 1 m ahead of `to`
    assert_float_equal(c.y, 0.0, 1e-12);
    assert_float_equal(c.yaw, 0.0, 1e-12);
}

static void test_true_poses_overlap_and_wrong_ones_stand_out(void**) {
    const Scene s;
    const double truth = worst_residual(s, s.poses, s.poses);
    // A frame stitched 1 mm off, a turn mirrored, the tilt ignored.
    std::vector<RobotPose> shifted = s.poses, mirrored = s.poses, level = s.poses;
    shifted[6].x += 0.001;
    for (RobotPose& p : mirrored)
        p.yaw = -p.yaw;
    for (RobotPose& p : level)
        p.roll = p.pitch = 0;
    const double off = worst_residual(s, s.poses, shifted);
    const double wrong_turn = worst_residual(s, s.poses, mirrored);
    const double untilted = worst_residual(s, s.poses, level);
    std::printf(
        "# worst residual, grey levels: truth %.2f, 1 mm off %.2f, turn mirrored %.2f, "
        "tilt ignored %.2f\n",
        truth, off, wrong_turn, untilted);
    assert_true(truth < 2.0);
    assert_true(off > 4 * truth);
    assert_true(wrong_turn > 4 * truth);
    assert_true(untilted > 2 * truth);
}

static void test_exposure_and_vignetting_are_compensated(void**) {
    const Scene s;
    auto run = [&](bool flat, double& worst, double& gain_error) {
        mosaic::FloorMosaic m(s.grid(), s.cam, 160, 120, flat ? s.flat() : std::vector<float>{});
        worst = gain_error = 0;
        for (size_t k = 0; k < s.poses.size(); ++k) {
            const double exposure = k % 2 ? 0.8 : 1.15;  // the light flickers
            const auto f = s.frame(s.poses[k], exposure, true);
            const mosaic::FrameFit fit = m.add(f.data(), s.poses[k]);
            if (k == 0) continue;
            worst = std::max(worst, fit.residual);
            gain_error = std::max(gain_error, std::fabs(fit.gain * exposure / 1.15 - 1));
        }
    };
    double worst = 0, gain_error = 0, worst_raw = 0, gain_error_raw = 0;
    run(true, worst, gain_error);
    run(false, worst_raw, gain_error_raw);
    std::printf("# with the flat field: residual %.2f, gain error %.4f; without: %.2f, %.4f\n",
                worst, gain_error, worst_raw, gain_error_raw);
    assert_true(gain_error < 0.01);  // each frame brought to the first one's exposure
    assert_true(worst < 2.5);
    assert_true(worst_raw > 2 * worst);
}

static void test_draw_path_paints_the_line(void**) {
    mosaic::MosaicGrid g;
    g.m_per_px = 0.001;
    g.width = 50;
    g.height = 40;
    mosaic::RgbImage img{50, 40, std::vector<uint8_t>(50 * 40 * 3, 0)};
    // From 10 mm below the top edge, 10 mm forward (up), then 20 mm left.
    mosaic::draw_path(img, g, {{-0.03, -0.01, 0}, {-0.02, -0.01, 0}, {-0.02, 0.01, 0}},
                      mosaic::Rgb{255, 0, 0}, 2);
    auto red = [&](int col, int row) { return img.pixels[(row * 50 + col) * 3] == 255; };
    assert_true(red(10, 29));
    assert_true(red(10, 25));
    assert_true(red(10, 19));
    assert_true(red(5, 19));  // the turn left: towards column 0
    assert_false(red(20, 25));
    assert_false(red(10, 35));
}

namespace {

struct Png {
    int width = 0, height = 0;
    std::vector<uint8_t> rgb;
    std::string bytes;
    const uint8_t* at(int col, int row) const { return &rgb[(row * width + col) * 3]; }
};

Png read_png(const std::string& path) {
    Png p;
    p.bytes = test::read_file(path);
    png_image img{};
    img.version = PNG_IMAGE_VERSION;
    assert_true(png_image_begin_read_from_file(&img, path.c_str()) != 0);
    img.format = PNG_FORMAT_RGB;
    p.width = static_cast<int>(img.width);
    p.height = static_cast<int>(img.height);
    p.rgb.resize(PNG_IMAGE_SIZE(img));
    assert_true(png_image_finish_read(&img, nullptr, p.rgb.data(), 0, nullptr) != 0);
    return p;
}

// "key":value in the PNG's suelo-mosaic text chunk.
double chunk_number(const Png& p, const std::string& key) {
    const size_t chunk = p.bytes.find(std::string("suelo-mosaic\0{", 14));
    assert_true(chunk != std::string::npos);
    const size_t at = p.bytes.find("\"" + key + "\":", chunk);
    assert_true(at != std::string::npos);
    return std::atof(p.bytes.c_str() + at + key.size() + 3);
}

// The colour at a floor point, found through the chunk's placement.
const uint8_t* colour_at(const Png& p, double x, double y) {
    mosaic::MosaicGrid g;
    g.top_x = chunk_number(p, "top_x_m");
    g.left_y = chunk_number(p, "left_y_m");
    g.m_per_px = chunk_number(p, "m_per_px");
    double col = 0, row = 0;
    g.to_pixel(x, y, col, row);
    return p.at(static_cast<int>(std::lround(col)), static_cast<int>(std::lround(row)));
}

void write_tum(const std::string& path, const test::WrittenDataset& w, double yaw_sign,
               double dt = 0) {
    FILE* f = std::fopen(path.c_str(), "w");
    std::fprintf(f, "# t x y z qx qy qz qw\n");
    for (size_t k = 0; k < w.t.size(); ++k) {
        const test::Pose2& p = w.truth[k];
        std::fprintf(f, "%.9f %.9f %.9f 0 0 0 %.9f %.9f\n", w.t[k] + dt, p.x, yaw_sign * p.y,
                     std::sin(yaw_sign * p.yaw / 2), std::cos(yaw_sign * p.yaw / 2));
    }
    std::fclose(f);
}

Config mosaic_config() {
    Config cfg;
    cfg.imu.calibration_samples = 20;
    cfg.scheduler.lock_memory = false;
    cfg.camera.vignetting_exponent = 0;  // the test floor is rendered without
    return cfg;
}

struct Recording {
    test::TempDir dir;
    test::DriveSpec spec;
    test::WrittenDataset w;
    Recording() {
        spec.duration_s = 0.8;
        spec.write_groundtruth = true;
        w = test::write_dataset(dir.path(), spec);
    }
};

// The extent the frames cover, from the image corners (a pinhole camera:
// they are the extremes) at each true pose, in pixels of m_per_px.
void expected_size(const test::WrittenDataset& w, double m_per_px, int& width, int& height) {
    double min_x = 1e9, max_x = -1e9, min_y = 1e9, max_y = -1e9;
    const CameraGeometry& c = w.camera;
    for (const test::Pose2& p : w.truth)
        for (double u : {0.0, 2 * c.cx})
            for (double v : {0.0, 2 * c.cy}) {
                // Image right = body right (-y), image up = body forward (+x).
                const double bx = -(v - c.cy) / c.fy * c.height_m,
                             by = -(u - c.cx) / c.fx * c.height_m;
                const double x = p.x + std::cos(p.yaw) * bx - std::sin(p.yaw) * by;
                const double y = p.y + std::sin(p.yaw) * bx + std::cos(p.yaw) * by;
                min_x = std::min(min_x, x), max_x = std::max(max_x, x);
                min_y = std::min(min_y, y), max_y = std::max(max_y, y);
            }
    width = static_cast<int>(std::ceil((max_y - min_y) / m_per_px)) + 2;
    height = static_cast<int>(std::ceil((max_x - min_x) / m_per_px)) + 2;
}

}  // namespace

static void test_mosaic_by_the_ground_truth(void**) {
    Recording rec;
    write_tum(rec.dir.file("truth.tum"), rec.w, 1);
    MosaicOptions o;
    o.dataset = rec.dir.path();
    o.out = rec.dir.file("floor.png");
    o.trajectory = rec.dir.file("truth.tum");
    o.quiet = true;
    MosaicSummary s;
    assert_int_equal(run_mosaic(o, mosaic_config(), s), 0);
    print_mosaic_summary(s, stdout);
    int width = 0, height = 0;
    expected_size(rec.w, 1e-4, width, height);  // 40 mm up at f = 400: 0.1 mm a pixel
    assert_float_equal(s.mm_per_px, 0.1, 1e-9);
    assert_true(std::abs(s.width - width) <= 1 && std::abs(s.height - height) <= 1);
    assert_int_equal(s.frames_used, rec.w.t.size());
    assert_true(s.residual < 2.0);
    const Png png = read_png(o.out);
    assert_int_equal(png.width, s.width);
    assert_int_equal(png.height, s.height);
    assert_float_equal(chunk_number(png, "m_per_px"), 1e-4, 1e-12);
    // The trajectory, red, at its start and its end.
    const test::Pose2& end = rec.w.truth.back();
    for (const uint8_t* c : {colour_at(png, 0, 0), colour_at(png, end.x, end.y)}) {
        assert_int_equal(c[0], 214);
        assert_int_equal(c[1], 39);
    }
    // Stitched by a trajectory turning the wrong way: blurred, and the
    // dataset's ground truth (blue) parts from it.
    write_tum(rec.dir.file("mirrored.tum"), rec.w, -1);
    o.trajectory = rec.dir.file("mirrored.tum");
    MosaicSummary bad;
    assert_int_equal(run_mosaic(o, mosaic_config(), bad), 0);
    std::printf("# residual by the truth %.2f, by a mirrored turn %.2f grey levels\n", s.residual,
                bad.residual);
    assert_true(bad.residual > 3 * s.residual);
    assert_true(bad.gradient < s.gradient);
    assert_true(bad.groundtruth_drawn);
    const Png mirrored = read_png(o.out);
    const uint8_t* blue = colour_at(mirrored, end.x, end.y);
    assert_int_equal(blue[2], 180);
    assert_int_equal(blue[0], 31);
}

static void test_mosaic_command_and_bad_inputs(void**) {
    Recording rec;
    const std::string ds = rec.dir.path(), out = rec.dir.file("floor.png");
    test::write_file(rec.dir.file("test.conf"),
                     "[imu]\ncalibration_samples = 20\n[camera]\nvignetting_exponent = 0\n");
    const std::string conf = " --config " + rec.dir.file("test.conf");
    // By suelo's own poses (the replay's).
    test::CommandResult r = test::run_suelo("mosaic " + ds + " --out " + out + conf);
    std::printf("%s", r.output.c_str());
    assert_int_equal(r.exit_code, 0);
    assert_true(test::contains(r.output, "poses         suelo replay\n"));
    assert_true(test::contains(r.output, "residual      "));
    assert_true(read_png(out).width > 300);
    auto refused = [&](const std::string& args, int code, const std::string& why) {
        const test::CommandResult e = test::run_suelo("mosaic " + args);
        if (e.exit_code != code || !test::contains(e.output, why))
            std::printf("# suelo mosaic %s:\n%s", args.c_str(), e.output.c_str());
        assert_int_equal(e.exit_code, code);
        assert_true(test::contains(e.output, why));
    };
    refused(rec.dir.file("none") + " --out " + out, 1, "none/mav0/cam0/sensor.yaml: cannot open");
    refused(ds + " --out " + rec.dir.file("no/such/dir.png"), 1, "cannot write");
    test::write_file(rec.dir.file("empty.tum"), "# nothing\n");
    refused(ds + " --out " + out + " --trajectory " + rec.dir.file("empty.tum"), 1,
            "the trajectory has no poses");
    write_tum(rec.dir.file("later.tum"), rec.w, 1, 100.0);
    refused(ds + " --out " + out + " --trajectory " + rec.dir.file("later.tum"), 1,
            "no frame has a pose");
    test::write_file(rec.dir.file("bad.tum"), "0 0 0 0 0 0 0 1\n0.5 0 0 0 0 0\n");
    refused(ds + " --out " + out + " --trajectory " + rec.dir.file("bad.tum"), 1, "bad.tum:2: ");
    refused(ds + " --out " + out + " --mm-per-px 0.001" + conf, 1, "use --mm-per-px");
    refused(ds + " --out " + out + " --step 0", 2, "--step '0'");
    refused(ds, 2, "--out FILE.png is required");
    // A refused run leaves the PNG of the last good one, and nothing else.
    assert_true(read_png(out).width > 300);
    assert_true(test::read_file(out + ".tmp").empty());
}

// Issue 24 item 6: one pose far away (x = 1e6 or 1e300) made a negative
// grid size from an unchecked cast and aborted; item 4: --out over a FIFO.
static void test_mosaic_far_pose_and_odd_out_are_refused(void**) {
    Recording rec;
    const std::string ds = rec.dir.path(), out = rec.dir.file("floor.png");
    for (const char* far : {"1000000", "1e300"}) {
        write_tum(rec.dir.file("far.tum"), rec.w, 1);
        std::string text = test::read_file(rec.dir.file("far.tum"));
        const size_t line = text.find('\n', text.find('\n', text.find('\n') + 1) + 1) + 1;
        const size_t x = text.find(' ', line) + 1;
        text.replace(x, text.find(' ', x) - x, far);
        test::write_file(rec.dir.file("far.tum"), text);
        const test::CommandResult r = test::run_suelo("mosaic " + ds + " --out " + out +
                                                      " --trajectory " + rec.dir.file("far.tum"));
        if (r.exit_code != 1) std::printf("%s", r.output.c_str());
        assert_int_equal(r.exit_code, 1);
        assert_true(test::contains(r.output, "more than a mosaic covers (1000 m each way)"));
    }
    const std::string fifo = rec.dir.file("fifo.png");
    assert_int_equal(mkfifo(fifo.c_str(), 0600), 0);
    write_tum(rec.dir.file("truth.tum"), rec.w, 1);
    const test::CommandResult r = test::run_suelo("mosaic " + ds + " --out " + fifo +
                                                  " --trajectory " + rec.dir.file("truth.tum"));
    assert_int_equal(r.exit_code, 1);
    assert_true(test::contains(r.output, fifo + ": cannot write: a FIFO, not a regular file"));
    assert_false(test::contains(r.output, "frames "));  // refused before the work
    struct stat st {};
    assert_int_equal(lstat(fifo.c_str(), &st), 0);
    assert_true(S_ISFIFO(st.st_mode));
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_grid_and_poses_between_samples),
        cmocka_unit_test(test_true_poses_overlap_and_wrong_ones_stand_out),
        cmocka_unit_test(test_exposure_and_vignetting_are_compensated),
        cmocka_unit_test(test_draw_path_paints_the_line),
        cmocka_unit_test(test_mosaic_by_the_ground_truth),
        cmocka_unit_test(test_mosaic_command_and_bad_inputs),
        cmocka_unit_test(test_mosaic_far_pose_and_odd_out_are_refused),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
