// Patch selection against OpenCV's ORB (thesis Sec. 6.2, Table 6.1, Figs.
// 6.4/6.5): the time each takes on the same frames, and how well the
// patches each picks condition a direct alignment. ORB's patches are m x m
// centred on its keypoints; suelo's are its selector's (vo/patch_selector).
// Per patch, between frame k and frame k+1:
//   min eigen  the structure tensor's smaller eigenvalue per pixel
//              (vo::score_patch, (Sobel units)^2; what suelo selects on)
//   curvature  the smaller eigenvalue of the SSD surface's Hessian at its
//              minimum, per pixel (grey levels^2 per px^2)
//   margin     (the least SSD more than 1 px from the minimum - the
//              minimum) per pixel: how far the true match stands out
//   ratio      that second-best SSD over the best (higher: sharper)
// over the +/-r search of the configured area (suelo error-surface draws
// one such surface). Numbers only, never pass/fail. Host only: this is the
// one program linked with OpenCV.
//   bench_orb                      the simulator's floor along a drive
//   bench_orb DATASET [PAIRS]      PAIRS (20) frame pairs spread over a dataset
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include "dataset/euroc_dataset.h"
#include "drivers/image_file.h"
#include "drivers/mjpeg_decoder.h"
#include "drivers/png_decoder.h"
#include "firmware/config/config.h"
#include "hal/sim/floor_view.h"
#include "vo/flat_field.h"
#include "vo/patch_selector.h"

using namespace suelo;
using Clock = std::chrono::steady_clock;

namespace {

struct FramePair {
    vo::Image a, b;
};

double ms_since(Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// ---- the frames ----

double xorshift(uint32_t& r) {
    r ^= r << 13;
    r ^= r >> 17;
    r ^= r << 5;
    return static_cast<double>(r);
}

// Triangular sensor noise of RMS `rms` grey levels, as the simulator's
// camera adds it: without any, the best SSD would be 0.
void add_noise(vo::Image& img, double rms, uint32_t& r) {
    const double scale = rms * std::sqrt(6.0) / 4294967296.0 * 0.5;
    uint8_t* p = img.data();
    for (size_t i = 0; i < static_cast<size_t>(img.width()) * img.height(); ++i) {
        const double n = (xorshift(r) + xorshift(r) - 4294967296.0) * scale;
        p[i] = static_cast<uint8_t>(std::clamp(std::lround(p[i] + n), 0L, 255L));
    }
}

// The simulator's procedural floor seen along a drive with a slow turn,
// 1.5 px per frame, 640 x 480.
std::vector<FramePair> sim_pairs(int count) {
    CameraGeometry cam;
    cam.fx = cam.fy = 500;
    cam.cx = 319.5;
    cam.cy = 239.5;
    cam.height_m = 0.05;
    const sim::FloorTexture tex(21, 0.0004);
    std::vector<FramePair> pairs(count, FramePair{vo::Image(640, 480), vo::Image(640, 480)});
    sim::Pose2 pose;
    uint32_t rng = 12345;
    for (FramePair& p : pairs) {
        for (vo::Image* img : {&p.a, &p.b}) {
            sim::render_view(tex, pose, cam, img->data(), 640, 480, 640);
            add_noise(*img, 1.5, rng);
            pose.x += 1.5e-4 * std::cos(pose.yaw);
            pose.y += 1.5e-4 * std::sin(pose.yaw);
            pose.yaw += 0.002;
        }
        pose.x += 3e-3;  // the next pair further on
    }
    return pairs;
}

bool read_file(const std::string& path, std::vector<uint8_t>& bytes) {
    FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) return false;
    uint8_t buf[65536];
    size_t n;
    bytes.clear();
    while ((n = std::fread(buf, 1, sizeof buf, f)) > 0)
        bytes.insert(bytes.end(), buf, buf + n);
    std::fclose(f);
    return true;
}

// One frame decoded (JPEG or PNG) and corrected for vignetting, as the
// pipeline sees it.
bool load_frame(const hal::EurocDataset& ds, size_t k, const vo::FlatField& flat, vo::Image& img) {
    std::vector<uint8_t> bytes;
    int r = -1;
    if (read_file(ds.frames[k].path, bytes)) {
        if (drivers::image_file_kind(bytes.data(), bytes.size()) == drivers::ImageFileKind::kPng)
            r = drivers::PngDecoder(ds.width, ds.height)
                    .decode(bytes.data(), bytes.size(), img.data());
        else
            r = drivers::MjpegDecoder(ds.width, ds.height)
                    .decode(bytes.data(), bytes.size(), img.data());
    }
    if (r != 0) {
        std::fprintf(stderr, "bench_orb: %s: cannot read or decode\n", ds.frames[k].path.c_str());
        return false;
    }
    flat.apply(img.data());
    return true;
}

// `count` pairs (k, k+1) spread evenly over the dataset.
bool dataset_pairs(const char* root, int count, std::vector<FramePair>& pairs, std::string& what) {
    hal::EurocDataset ds;
    std::string error;
    if (!hal::load_euroc(root, ds, error)) {
        std::fprintf(stderr, "bench_orb: %s\n", error.c_str());
        return false;
    }
    const vo::FlatField flat(ds.camera, ds.width, ds.height, Config{}.camera.vignetting_exponent);
    for (int i = 0; i < count; ++i) {
        const size_t k = (ds.frames.size() - 1) * static_cast<size_t>(i) / count;
        FramePair p{vo::Image(ds.width, ds.height), vo::Image(ds.width, ds.height)};
        if (!load_frame(ds, k, flat, p.a) || !load_frame(ds, k + 1, flat, p.b)) return false;
        pairs.push_back(std::move(p));
    }
    what = std::string(root) + " (" + std::to_string(ds.frames.size()) + " frames)";
    return true;
}

// ---- the measures ----

struct Conditioning {
    std::vector<double> min_eigen, curvature, margin, ratio;
    size_t patches = 0;
};

// Patch (x, y) of a against b over +/-r: SSD at every shift, row-major.
std::vector<int64_t> ssd_surface(const vo::ImageView& a, const vo::ImageView& b, int x, int y,
                                 int m, int r) {
    const int side = 2 * r + 1;
    std::vector<int64_t> cost(static_cast<size_t>(side) * side);
    for (int dy = -r; dy <= r; ++dy)
        for (int dx = -r; dx <= r; ++dx) {
            int64_t ssd = 0;
            for (int j = 0; j < m; ++j) {
                const uint8_t* pa = a.row(y + j) + x;
                const uint8_t* pb = b.row(y + j + dy) + x + dx;
                for (int i = 0; i < m; ++i) {
                    const int d = pb[i] - pa[i];
                    ssd += d * d;
                }
            }
            cost[static_cast<size_t>(dy + r) * side + (dx + r)] = ssd;
        }
    return cost;
}

// Curvature, margin and ratio of one surface (see the top of the file).
void score_surface(const std::vector<int64_t>& c, int side, double pixels, Conditioning& out) {
    const size_t best = static_cast<size_t>(std::min_element(c.begin(), c.end()) - c.begin());
    const int bx = static_cast<int>(best) % side, by = static_cast<int>(best) / side;
    int64_t second = INT64_MAX;
    for (int y = 0; y < side; ++y)
        for (int x = 0; x < side; ++x)
            if (std::abs(x - bx) > 1 || std::abs(y - by) > 1)
                second = std::min(second, c[static_cast<size_t>(y) * side + x]);
    const double c0 = static_cast<double>(c[best]);
    double curvature = 0;  // a minimum on the edge of the search: no bowl around it
    if (bx > 0 && by > 0 && bx < side - 1 && by < side - 1) {
        auto at = [&](int dx, int dy) {
            return static_cast<double>(c[static_cast<size_t>(by + dy) * side + bx + dx]);
        };
        const double hxx = at(1, 0) + at(-1, 0) - 2 * c0, hyy = at(0, 1) + at(0, -1) - 2 * c0;
        const double hxy = (at(1, 1) - at(1, -1) - at(-1, 1) + at(-1, -1)) / 4;
        curvature = ((hxx + hyy) / 2 - std::hypot((hxx - hyy) / 2, hxy)) / pixels;
    }
    out.curvature.push_back(curvature);
    out.margin.push_back((static_cast<double>(second) - c0) / pixels);
    out.ratio.push_back(static_cast<double>(second) / std::max(c0, 1.0));
}

void score_patch(const FramePair& p, int x, int y, const vo::SelectorParams& sp, int r,
                 Conditioning& out) {
    out.min_eigen.push_back(
        vo::score_patch(p.a.view(), x, y, sp.patch, sp.sobel_threshold).min_eigen);
    score_surface(ssd_surface(p.a.view(), p.b.view(), x, y, sp.patch, r), 2 * r + 1,
                  static_cast<double>(sp.patch) * sp.patch, out);
    ++out.patches;
}

double quantile(std::vector<double> v, double q) {
    if (v.empty()) return NAN;
    std::sort(v.begin(), v.end());
    return v[static_cast<size_t>(q * static_cast<double>(v.size() - 1) + 0.5)];
}

// ---- the selectors ----

struct Row {
    std::string name;
    double ms = NAN;      // per frame
    double picked = NAN;  // per frame
    Conditioning cond;
};

template <typename F>
double time_ms_per_frame(const std::vector<FramePair>& pairs, int reps, F select) {
    const auto t0 = Clock::now();
    for (int i = 0; i < reps; ++i)
        for (const FramePair& p : pairs)
            select(p);
    return ms_since(t0) / (reps * static_cast<double>(pairs.size()));
}

Row suelo_row(const char* name, const std::vector<FramePair>& pairs, const vo::SelectorParams& sp,
              int r) {
    Row row{name, 0, 0, {}};
    vo::PatchSet set;
    row.ms = time_ms_per_frame(
        pairs, 5, [&](const FramePair& p) { vo::select_patches(p.a.view(), sp, r + 2, set); });
    for (const FramePair& p : pairs) {
        vo::select_patches(p.a.view(), sp, r + 2, set);
        row.picked += static_cast<double>(set.count) / static_cast<double>(pairs.size());
        for (int i = 0; i < set.count; ++i)
            score_patch(p, set.patches[i].x, set.patches[i].y, sp, r, row.cond);
    }
    return row;
}

cv::Mat as_mat(const vo::Image& img) {
    return cv::Mat(img.height(), img.width(), CV_8UC1, const_cast<uint8_t*>(img.view().data));
}

// The top-left of an m x m patch centred on the keypoint, when the patch
// and its +/-r search lie inside the image (with the Sobel's 1 px border).
bool orb_patch(const cv::KeyPoint& kp, const vo::Image& img, int m, int r, int& x, int& y) {
    x = static_cast<int>(std::lround(kp.pt.x)) - m / 2;
    y = static_cast<int>(std::lround(kp.pt.y)) - m / 2;
    return x - r >= 1 && y - r >= 1 && x + m + r < img.width() - 1 && y + m + r < img.height() - 1;
}

// ORB's detector (its defaults: 500 features, 8 levels, FAST 20), timed
// with and without its descriptors; patches on every usable keypoint
// (`all`) and on the `top_n` strongest per frame (`top`).
void orb_rows(const std::vector<FramePair>& pairs, const vo::SelectorParams& sp, int r, int top_n,
              Row& all, Row& top, double& compute_ms) {
    cv::Ptr<cv::ORB> orb = cv::ORB::create();
    std::vector<cv::KeyPoint> kps;
    cv::Mat desc;
    all.ms =
        time_ms_per_frame(pairs, 5, [&](const FramePair& p) { orb->detect(as_mat(p.a), kps); });
    compute_ms = time_ms_per_frame(pairs, 5, [&](const FramePair& p) {
        orb->detectAndCompute(as_mat(p.a), cv::noArray(), kps, desc);
    });
    all.picked = top.picked = 0;
    for (const FramePair& p : pairs) {
        orb->detect(as_mat(p.a), kps);
        std::stable_sort(kps.begin(), kps.end(), [](const cv::KeyPoint& u, const cv::KeyPoint& v) {
            return u.response > v.response;
        });
        all.picked += static_cast<double>(kps.size()) / static_cast<double>(pairs.size());
        int used = 0, x = 0, y = 0;
        for (const cv::KeyPoint& kp : kps) {
            if (!orb_patch(kp, p.a, sp.patch, r, x, y)) continue;
            score_patch(p, x, y, sp, r, all.cond);
            if (used++ < top_n) score_patch(p, x, y, sp, r, top.cond);
        }
        top.picked +=
            static_cast<double>(std::min(used, top_n)) / static_cast<double>(pairs.size());
    }
}

// ---- the report ----

std::string p10_median(const std::vector<double>& v) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.1f / %.1f", quantile(v, 0.1), quantile(v, 0.5));
    return buf;
}

void print_row(const Row& r) {
    char ms[16] = "-";
    if (std::isfinite(r.ms)) std::snprintf(ms, sizeof ms, "%.3f", r.ms);
    std::printf("%-30s %9s %8.1f %7zu  %-17s %-17s %-17s %-17s\n", r.name.c_str(), ms, r.picked,
                r.cond.patches, p10_median(r.cond.min_eigen).c_str(),
                p10_median(r.cond.curvature).c_str(), p10_median(r.cond.margin).c_str(),
                p10_median(r.cond.ratio).c_str());
}

// "1.23x (0.45x)": ORB's median over suelo's, and the same of the p10.
std::string ratio(const Row& orb, const Row& suelo, std::vector<double> Conditioning::*measure) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.2fx (%.2fx)",
                  quantile(orb.cond.*measure, 0.5) / quantile(suelo.cond.*measure, 0.5),
                  quantile(orb.cond.*measure, 0.1) / quantile(suelo.cond.*measure, 0.1));
    return buf;
}

void print_ratio(const char* name, const Row& orb, double orb_ms, const Row& suelo) {
    std::printf(
        "ratio %s / suelo: time %.2fx; median (p10): min eigen %s, curvature %s, margin %s, "
        "ratio %s\n",
        name, orb_ms / suelo.ms, ratio(orb, suelo, &Conditioning::min_eigen).c_str(),
        ratio(orb, suelo, &Conditioning::curvature).c_str(),
        ratio(orb, suelo, &Conditioning::margin).c_str(),
        ratio(orb, suelo, &Conditioning::ratio).c_str());
}

}  // namespace

int main(int argc, char** argv) {
    const int count = argc > 2 ? std::atoi(argv[2]) : 20;
    if (count < 1) {
        std::fprintf(stderr, "usage: bench_orb [DATASET [PAIRS]]\n");
        return 2;
    }
    std::vector<FramePair> pairs;
    std::string what = "the simulator's floor (seed 21), 1.5 px a frame, noise 1.5 grey levels RMS";
    if (argc > 1 && !dataset_pairs(argv[1], count, pairs, what)) return 1;
    if (argc <= 1) pairs = sim_pairs(count);
    cv::setNumThreads(1);  // one core each, as suelo's selector

    const Config cfg;
    vo::SelectorParams sp;
    sp.patch = cfg.vo.patch_size;
    sp.area = cfg.vo.search_area;
    sp.sobel_threshold = cfg.vo.sobel_threshold;
    sp.min_edge_pixels = cfg.vo.min_edge_pixels;
    sp.min_eigen = cfg.vo.min_eigen;
    sp.max_patches = cfg.vo.max_patches;
    const int r = (sp.area - sp.patch) / 2;
    std::printf("bench_orb: %zu frame pairs of %dx%d, %s; patch %d px, SSD over +/-%d px\n",
                pairs.size(), pairs[0].a.width(), pairs[0].a.height(), what.c_str(), sp.patch, r);

    const Row suelo = suelo_row("suelo selector", pairs, sp, r);
    vo::SelectorParams thesis_sp = sp;
    thesis_sp.min_eigen = 0;
    const Row thesis = suelo_row("thesis rule (min_eigen 0)", pairs, thesis_sp, r);
    Row orb_all{"ORB detect, every keypoint", 0, 0, {}};
    Row orb_top{"ORB, strongest N (N = suelo's)", NAN, 0, {}};
    double compute_ms = 0;
    orb_rows(pairs, sp, r, static_cast<int>(std::lround(suelo.picked)), orb_all, orb_top,
             compute_ms);

    std::printf("%-30s %9s %8s %7s  %-17s %-17s %-17s %-17s\n", "", "ms/frame", "picked", "scored",
                "min eigen", "curvature", "margin", "ratio");
    std::printf("%-30s %9s %8s %7s  %-17s %-17s %-17s %-17s\n", "", "", "/frame", "patches",
                "p10 / median", "p10 / median", "p10 / median", "p10 / median");
    for (const Row& row : {suelo, thesis, orb_all, orb_top})
        print_row(row);
    std::printf("%-30s %9.3f\n", "ORB detect + descriptors", compute_ms);
    print_ratio("ORB (every keypoint)", orb_all, orb_all.ms, suelo);
    print_ratio("ORB (strongest N)", orb_top, orb_all.ms, suelo);
    return 0;
}
