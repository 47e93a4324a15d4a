// The frame decoders (MJPEG via libjpeg-turbo, PNG via libpng) against
// images encoded here, and the SVG writer's output: its geometry (x forward
// is up, y left is left), its escaping and its refusals.
#include <png.h>
#include <turbojpeg.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "app/svg_plot.h"
#include "drivers/image_file.h"
#include "drivers/mjpeg_decoder.h"
#include "drivers/png_decoder.h"
#include "tests/support/cmocka.h"
#include "tests/support/util.h"

using namespace suelo;

namespace {

constexpr int kW = 64, kH = 48;

// A smooth image with detail in both directions (JPEG keeps it well).
std::vector<uint8_t> test_image() {
    std::vector<uint8_t> img(kW * kH);
    for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x)
            img[y * kW + x] = static_cast<uint8_t>(
                std::lround(128 + 60 * std::sin(0.2 * x) * std::cos(0.15 * y) + y));
    return img;
}

std::vector<uint8_t> encode_jpeg(const std::vector<uint8_t>& img, int quality) {
    tjhandle tj = tjInitCompress();
    unsigned char* jpeg = nullptr;
    unsigned long size = 0;
    assert_int_equal(
        tjCompress2(tj, img.data(), kW, kW, kH, TJPF_GRAY, &jpeg, &size, TJSAMP_GRAY, quality, 0),
        0);
    std::vector<uint8_t> out(jpeg, jpeg + size);
    tjFree(jpeg);
    tjDestroy(tj);
    return out;
}

std::vector<uint8_t> encode_png(const std::vector<uint8_t>& img) {
    png_image pi{};
    pi.version = PNG_IMAGE_VERSION;
    pi.width = kW;
    pi.height = kH;
    pi.format = PNG_FORMAT_GRAY;
    png_alloc_size_t size = 0;
    assert_true(png_image_write_to_memory(&pi, nullptr, &size, 0, img.data(), kW, nullptr));
    std::vector<uint8_t> out(size);
    assert_true(png_image_write_to_memory(&pi, out.data(), &size, 0, img.data(), kW, nullptr));
    out.resize(size);
    return out;
}

std::string slurp(const std::string& path) {
    std::ifstream f(path);
    std::stringstream s;
    s << f.rdbuf();
    return s.str();
}

int max_abs_diff(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
    int m = 0;
    for (size_t i = 0; i < a.size(); ++i)
        m = std::max(m, std::abs(int(a[i]) - int(b[i])));
    return m;
}

}  // namespace

static void test_mjpeg_decodes_what_was_encoded(void**) {
    const std::vector<uint8_t> img = test_image();
    const std::vector<uint8_t> jpeg = encode_jpeg(img, 100);
    drivers::MjpegDecoder dec(kW, kH);
    assert_true(dec.ok());
    std::vector<uint8_t> grey(kW * kH, 0);
    assert_int_equal(dec.decode(jpeg.data(), jpeg.size(), grey.data()), 0);
    assert_true(max_abs_diff(img, grey) <= 2);  // quality 100: rounding in the DCT only
    // A lower quality loses more, but stays the same picture.
    const std::vector<uint8_t> q50 = encode_jpeg(img, 50);
    assert_int_equal(dec.decode(q50.data(), q50.size(), grey.data()), 0);
    const int d50 = max_abs_diff(img, grey);
    assert_true(d50 > 2 && d50 < 40);
}

static void test_mjpeg_refuses_bad_frames(void**) {
    const std::vector<uint8_t> jpeg = encode_jpeg(test_image(), 90);
    std::vector<uint8_t> grey(kW * kH, 0);
    drivers::MjpegDecoder other(kW / 2, kH / 2);  // another size than the frame's
    assert_true(other.decode(jpeg.data(), jpeg.size(), grey.data()) < 0);
    assert_true(std::string(other.last_error()).size() > 0);
    drivers::MjpegDecoder dec(kW, kH);
    assert_true(dec.decode(jpeg.data(), jpeg.size() / 2, grey.data()) < 0);  // truncated
    const uint8_t junk[16] = {1, 2, 3};
    assert_true(dec.decode(junk, sizeof junk, grey.data()) < 0);
}

static void test_png_decodes_losslessly(void**) {
    const std::vector<uint8_t> img = test_image();
    const std::vector<uint8_t> png = encode_png(img);
    drivers::PngDecoder dec(kW, kH);
    std::vector<uint8_t> grey(kW * kH, 0);
    assert_int_equal(dec.decode(png.data(), png.size(), grey.data()), 0);
    assert_memory_equal(grey.data(), img.data(), img.size());
    drivers::PngDecoder other(kW, kH + 1);
    assert_true(other.decode(png.data(), png.size(), grey.data()) < 0);
    assert_true(dec.decode(png.data(), png.size() - 20, grey.data()) < 0);  // truncated
    assert_int_equal(dec.corrupt(), 1);
}

// A recorded image file is PNG by its signature, JPEG otherwise (and
// whatever is too short to say).
static void test_image_file_kind(void**) {
    const std::vector<uint8_t> img = test_image();
    const std::vector<uint8_t> png = encode_png(img);
    const std::vector<uint8_t> jpeg = encode_jpeg(img, 90);
    assert_true(drivers::image_file_kind(png.data(), png.size()) == drivers::ImageFileKind::kPng);
    assert_true(drivers::image_file_kind(jpeg.data(), jpeg.size()) ==
                drivers::ImageFileKind::kJpeg);
    assert_true(drivers::image_file_kind(png.data(), 3) == drivers::ImageFileKind::kJpeg);
}

// The polyline of the series with this colour, as SVG coordinates.
static std::vector<std::pair<double, double>> polyline(const std::string& svg,
                                                       const std::string& colour) {
    std::vector<std::pair<double, double>> pts;
    const size_t at = svg.find("stroke=\"" + colour + "\" stroke-width=\"1.5\" points=\"");
    assert_true(at != std::string::npos);
    std::istringstream in(svg.substr(svg.find("points=\"", at) + 8));
    double x, y;
    char comma;
    while (in >> x >> comma >> y && comma == ',')
        pts.emplace_back(x, y);
    return pts;
}

static void test_trajectory_svg(void**) {
    test::TempDir tmp;
    const std::string path = tmp.file("t.svg");
    // Forward 1 m, then 1 m to the left.
    const std::vector<Series> series = {
        {"truth <gt>", "#222222", {{0, 0}, {1, 0}, {1, 1}}},
        {"estimate", "#d62728", {{0, 0}, {0.5, 0}}},
    };
    assert_true(write_trajectory_svg(path, "a & b", series));
    const std::string svg = slurp(path);
    assert_true(svg.rfind("<svg ", 0) == 0);
    assert_true(test::contains(svg, "</svg>"));
    assert_true(test::contains(svg, "a &amp; b"));
    assert_true(test::contains(svg, "truth &lt;gt&gt;"));
    const auto t = polyline(svg, "#222222");
    assert_int_equal(t.size(), 3);
    // x forward is up (SVG y decreases), y left is left (SVG x decreases),
    // equal axes: both legs of 1 m are as long on the page.
    assert_true(std::fabs(t[1].first - t[0].first) < 0.11);
    assert_true(t[1].second < t[0].second - 10);
    assert_true(std::fabs(t[2].second - t[1].second) < 0.11);
    assert_true(t[2].first < t[1].first - 10);
    assert_true(std::fabs((t[0].second - t[1].second) - (t[1].first - t[2].first)) < 0.2);
    const auto e = polyline(svg, "#d62728");
    assert_int_equal(e.size(), 2);
    assert_true(std::fabs((e[0].second - e[1].second) - 0.5 * (t[0].second - t[1].second)) < 0.2);
    assert_false(write_trajectory_svg(tmp.file("no/such/dir/t.svg"), "x", series));
}

static void test_surface_svg(void**) {
    test::TempDir tmp;
    const std::string path = tmp.file("s.svg");
    std::vector<double> cost(5 * 3);
    for (size_t i = 0; i < cost.size(); ++i)
        cost[i] = static_cast<double>(i);
    assert_true(write_surface_svg(path, "surface", cost, 5, 3, 2, 1, 0.25, -0.25));
    const std::string svg = slurp(path);
    size_t cells = 0;
    for (size_t at = svg.find("<rect x="); at != std::string::npos;
         at = svg.find("<rect x=", at + 1))
        ++cells;
    assert_int_equal(cells, 15);                  // one per cost, the heat map
    assert_true(test::contains(svg, "#4401"));    // the lowest cost: the ramp's dark end
    assert_true(test::contains(svg, "#fde7"));    // the highest: its yellow end
    assert_true(test::contains(svg, "<circle"));  // the marked optimum
    assert_false(write_surface_svg(path, "bad", cost, 4, 3, 0, 0, 0, 0));  // size mismatch
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_mjpeg_decodes_what_was_encoded),
        cmocka_unit_test(test_mjpeg_refuses_bad_frames),
        cmocka_unit_test(test_png_decodes_losslessly),
        cmocka_unit_test(test_image_file_kind),
        cmocka_unit_test(test_trajectory_svg),
        cmocka_unit_test(test_surface_svg),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
