// The MJPEG decoder's two paths: a grey JPEG decoded as its one plane
// (straight into the caller's buffer) must give exactly the pixels of the
// grey colour conversion, a colour (YCbCr 4:2:0) JPEG its luma; damage and
// a wrong size are refused on both paths.
#include <turbojpeg.h>

#include <cerrno>
#include <cstdint>
#include <random>
#include <vector>

#include "drivers/mjpeg_decoder.h"
#include "tests/support/cmocka.h"

using suelo::drivers::MjpegDecoder;

namespace {

constexpr int kW = 64, kH = 48;

std::vector<uint8_t> test_picture() {
    std::vector<uint8_t> px(kW * kH);
    std::mt19937 rng(5);
    for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x)
            px[y * kW + x] = static_cast<uint8_t>((x * 7 + y * 3) % 200 + rng() % 40);
    return px;
}

std::vector<uint8_t> encode(const std::vector<uint8_t>& grey, int subsamp) {
    tjhandle h = tjInitCompress();
    unsigned char* buf = nullptr;
    unsigned long size = 0;
    std::vector<uint8_t> rgb(grey.size() * 3);
    for (size_t i = 0; i < grey.size(); ++i)
        rgb[3 * i] = rgb[3 * i + 1] = rgb[3 * i + 2] = grey[i];
    const int r =
        subsamp == TJSAMP_GRAY
            ? tjCompress2(h, grey.data(), kW, kW, kH, TJPF_GRAY, &buf, &size, subsamp, 90, 0)
            : tjCompress2(h, rgb.data(), kW, 3 * kW, kH, TJPF_RGB, &buf, &size, subsamp, 90, 0);
    std::vector<uint8_t> out;
    if (r == 0) out.assign(buf, buf + size);
    tjFree(buf);
    tjDestroy(h);
    return out;
}

// The reference: libjpeg-turbo's grey colour conversion.
std::vector<uint8_t> reference_decode(const std::vector<uint8_t>& jpeg) {
    std::vector<uint8_t> out(kW * kH);
    tjhandle h = tjInitDecompress();
    const int r = tjDecompress2(h, jpeg.data(), jpeg.size(), out.data(), kW, kW, kH, TJPF_GRAY, 0);
    tjDestroy(h);
    assert_int_equal(r, 0);
    return out;
}

}  // namespace

static void test_grey_plane_equals_grey_conversion(void**) {
    const std::vector<uint8_t> pic = test_picture();
    const std::vector<uint8_t> jpeg = encode(pic, TJSAMP_GRAY);
    assert_true(jpeg.size() > 100);
    const std::vector<uint8_t> want = reference_decode(jpeg);
    MjpegDecoder dec(kW, kH);
    std::vector<uint8_t> got(kW * kH, 0xAA);
    assert_int_equal(dec.decode(jpeg.data(), jpeg.size(), got.data()), 0);
    assert_memory_equal(got.data(), want.data(), want.size());
    // And it is the picture, to JPEG's precision.
    int worst = 0;
    for (size_t i = 0; i < pic.size(); ++i)
        worst = std::max(worst, std::abs(int(got[i]) - int(pic[i])));
    assert_in_range(worst, 0, 20);
}

static void test_colour_jpeg_gives_its_luma(void**) {
    const std::vector<uint8_t> jpeg = encode(test_picture(), TJSAMP_420);
    assert_true(jpeg.size() > 100);
    const std::vector<uint8_t> want = reference_decode(jpeg);
    MjpegDecoder dec(kW, kH);
    std::vector<uint8_t> got(kW * kH);
    assert_int_equal(dec.decode(jpeg.data(), jpeg.size(), got.data()), 0);
    assert_memory_equal(got.data(), want.data(), want.size());
}

static void test_damage_and_size_refused_on_both_paths(void**) {
    for (int subsamp : {TJSAMP_GRAY, TJSAMP_420}) {
        const std::vector<uint8_t> jpeg = encode(test_picture(), subsamp);
        std::vector<uint8_t> got(kW * kH);
        MjpegDecoder dec(kW, kH);
        // Truncated: a premature end of data is a warning, and warnings fail.
        assert_int_equal(dec.decode(jpeg.data(), jpeg.size() / 2, got.data()), -EINVAL);
        MjpegDecoder other(kW * 2, kH);
        assert_int_equal(other.decode(jpeg.data(), jpeg.size(), got.data()), -ERANGE);
        assert_int_equal(dec.stats().corrupt, 1);
        assert_int_equal(other.stats().wrong_size, 1);
    }
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_grey_plane_equals_grey_conversion),
        cmocka_unit_test(test_colour_jpeg_gives_its_luma),
        cmocka_unit_test(test_damage_and_size_refused_on_both_paths),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
