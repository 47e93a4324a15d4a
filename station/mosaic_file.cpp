#include "station/mosaic_file.h"

#include <fcntl.h>
#include <png.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "base/input_file.h"
#include "station/bounded_json.h"

namespace suelo::station {
namespace {

using json = nlohmann::json;

// What the libpng pass reads from and writes to: plain data only, since
// libpng reports errors by longjmp and no C++ object may live across one.
struct PngPass {
    const std::string* png;
    size_t at;
    uint32_t width, height;
    char chunk[kMaxPlacementBytes + 1];
    size_t chunk_len;
    int chunks;  // suelo-mosaic chunks seen
    char error[200];
    char warning[120];  // libpng's last: often the detail behind an error
};

void on_png_error(png_structp png, png_const_charp msg) {
    auto* p = static_cast<PngPass*>(png_get_error_ptr(png));
    if (p->warning[0])
        std::snprintf(p->error, sizeof p->error, "not a valid PNG: %s (%s)", msg, p->warning);
    else
        std::snprintf(p->error, sizeof p->error, "not a valid PNG: %s", msg);
    png_longjmp(png, 1);
}

void on_png_warning(png_structp png, png_const_charp msg) {
    auto* p = static_cast<PngPass*>(png_get_error_ptr(png));
    std::snprintf(p->warning, sizeof p->warning, "%s", msg);
}

// A refusal of ours from inside the libpng pass: the message as it is.
[[noreturn]] void refuse(png_structp png, PngPass& p, const char* why) {
    std::snprintf(p.error, sizeof p.error, "%s", why);
    png_longjmp(png, 1);
}

void read_png_bytes(png_structp png, png_bytep out, size_t n) {
    auto* p = static_cast<PngPass*>(png_get_io_ptr(png));
    if (n > p->png->size() - p->at) png_error(png, "truncated");
    std::memcpy(out, p->png->data() + p->at, n);
    p->at += n;
}

// The suelo-mosaic chunk among the text chunks libpng read (before or
// after the image data), copied into the pass.
void take_chunk(png_structp png, png_infop info, PngPass& p) {
    png_textp text = nullptr;
    int n = 0;
    png_get_text(png, info, &text, &n);
    for (int i = 0; i < n; ++i) {
        if (std::strcmp(text[i].key, "suelo-mosaic") != 0) continue;
        const size_t len = text[i].compression >= PNG_ITXT_COMPRESSION_NONE ? text[i].itxt_length
                                                                            : text[i].text_length;
        ++p.chunks;
        if (len > kMaxPlacementBytes) refuse(png, p, "suelo-mosaic chunk longer than 4096 bytes");
        if (len > 0) std::memcpy(p.chunk, text[i].text, len);
        p.chunk_len = len;
    }
}

// Every row decoded (and so every IDAT CRC and the zlib stream checked),
// into one row's buffer; called under png_pass()'s setjmp.
void decode_rows(png_structp png, int passes, uint32_t height, png_bytep row) {
    for (int pass = 0; pass < passes; ++pass)
        for (uint32_t y = 0; y < height; ++y)
            png_read_row(png, row, nullptr);
}

// The whole PNG through libpng. True, or false with p.error set.
bool png_pass(PngPass& p) {
    png_structp png =
        png_create_read_struct(PNG_LIBPNG_VER_STRING, &p, on_png_error, on_png_warning);
    png_infop info = png ? png_create_info_struct(png) : nullptr;
    png_infop end = info ? png_create_info_struct(png) : nullptr;
    png_bytep volatile row = nullptr;
    if (!end) {
        std::snprintf(p.error, sizeof p.error, "out of memory");
        png_destroy_read_struct(&png, &info, &end);
        return false;
    }
    if (setjmp(png_jmpbuf(png))) {
        png_free(png, row);
        png_destroy_read_struct(&png, &info, &end);
        return false;
    }
    png_set_read_fn(png, &p, read_png_bytes);
    // A CRC error in any chunk is an error, the text chunks' too (libpng's
    // default drops a bad ancillary chunk with a warning).
    png_set_crc_action(png, PNG_CRC_ERROR_QUIT, PNG_CRC_ERROR_QUIT);
    // libpng allocates what a chunk declares before reading it: no chunk
    // (but the image data) beyond 1 MB, and its "benign" errors, which it
    // would only warn about and read on (that limit among them), are errors.
    png_set_chunk_malloc_max(png, 1u << 20);
    png_set_benign_errors(png, 0);
    png_read_info(png, info);
    p.width = png_get_image_width(png, info);
    p.height = png_get_image_height(png, info);
    if (p.width > kMaxMosaicSide || p.height > kMaxMosaicSide) {
        char why[96];
        std::snprintf(why, sizeof why, "%u x %u px, larger than %u x %u", p.width, p.height,
                      kMaxMosaicSide, kMaxMosaicSide);
        refuse(png, p, why);
    }
    take_chunk(png, info, p);
    const int passes = png_set_interlace_handling(png);
    png_read_update_info(png, info);
    row = static_cast<png_bytep>(png_malloc(png, png_get_rowbytes(png, info)));
    decode_rows(png, passes, p.height, row);
    png_read_end(png, end);
    take_chunk(png, end, p);
    png_free(png, row);
    png_destroy_read_struct(&png, &info, &end);
    return true;
}

// A number in [lo, hi] under `key`; "" or what is wrong.
std::string number_in(const json& j, const char* key, double lo, double hi, double& out) {
    const auto it = j.find(key);
    if (it == j.end()) return std::string("no \"") + key + "\"";
    if (!it->is_number())
        return std::string("\"") + key + "\" is " + it->type_name() + ", not a number";
    out = it->get<double>();
    if (!std::isfinite(out) || out < lo || out > hi) {
        char b[160];
        std::snprintf(b, sizeof b, "\"%s\" %.9g is outside %g..%g", key, out, lo, hi);
        return b;
    }
    return "";
}

// A whole number equal to the image's `expected`; "" or what is wrong.
std::string size_is(const json& j, const char* key, uint32_t expected) {
    const auto it = j.find(key);
    if (it == j.end()) return std::string("no \"") + key + "\"";
    if (!it->is_number_integer()) return std::string("\"") + key + "\" is not a whole number";
    if (it->get<int64_t>() != int64_t{expected})
        return std::string("\"") + key + "\" is not the image's (" + std::to_string(expected) + ")";
    return "";
}

}  // namespace

bool read_mosaic_png(const std::string& png, uint32_t& width, uint32_t& height, std::string& chunk,
                     std::string& error) {
    PngPass p{};
    p.png = &png;
    if (!png_pass(p)) return error = p.error, false;
    if (p.chunks == 0) return error = "no \"suelo-mosaic\" text chunk", false;
    if (p.chunks > 1) return error = "more than one \"suelo-mosaic\" text chunk", false;
    width = p.width;
    height = p.height;
    chunk.assign(p.chunk, p.chunk_len);
    return true;
}

bool parse_mosaic_placement(const std::string& text, uint32_t width, uint32_t height,
                            MosaicPlacement& out, std::string& error) {
    json j;
    // The chunk is one flat object: depth 1, a few dozen values at most.
    if (!parse_bounded_json(text.data(), text.size(), JsonBounds{kMaxPlacementBytes, 1, 64}, j,
                            error))
        return false;
    if (!j.is_object())
        return error = std::string("a JSON ") + j.type_name() + ", not an object", false;
    MosaicPlacement p;
    p.width = width;
    p.height = height;
    for (const std::string& why :
         {number_in(j, "top_x_m", -kMaxMosaicOffsetM, kMaxMosaicOffsetM, p.top_x_m),
          number_in(j, "left_y_m", -kMaxMosaicOffsetM, kMaxMosaicOffsetM, p.left_y_m),
          number_in(j, "m_per_px", kMinMPerPx, kMaxMPerPx, p.m_per_px), size_is(j, "width", width),
          size_is(j, "height", height)})
        if (!why.empty()) return error = why, false;
    out = p;
    return true;
}

std::string placement_json(const MosaicPlacement& p) {
    return json{{"top_x_m", p.top_x_m},
                {"left_y_m", p.left_y_m},
                {"m_per_px", p.m_per_px},
                {"width", p.width},
                {"height", p.height}}
        .dump();
}

bool load_mosaic_file(const std::string& path, MosaicFile& out, std::string& error) {
    std::string png, chunk, why;
    uint32_t width = 0, height = 0;
    MosaicPlacement p;
    // A regular file within the mosaic's bound (base/input_file.h: never
    // blocking on a FIFO, checked on the descriptor it is read from).
    if (!read_input_file(path, InputKind::kMosaic, png, error)) return false;
    if (!read_mosaic_png(png, width, height, chunk, why)) {
        error = path + ": " + why + " (write it with suelo mosaic)";
        return false;
    }
    if (!parse_mosaic_placement(chunk, width, height, p, why)) {
        error = path + ": suelo-mosaic chunk: " + why;
        return false;
    }
    out.png = std::move(png);
    out.placement = placement_json(p);
    return true;
}

}  // namespace suelo::station
