#include "station/mosaic_file.h"

#include <sys/stat.h>

#include <nlohmann/json.hpp>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>

namespace suelo::station {
namespace {

uint32_t big_endian(const std::string& s, size_t at) {
    const auto b = [&](size_t i) { return static_cast<uint32_t>(static_cast<uint8_t>(s[at + i])); };
    return b(0) << 24 | b(1) << 16 | b(2) << 8 | b(3);
}

bool read_whole(const std::string& path, std::string& bytes, std::string& error) {
    struct stat st {};
    if (stat(path.c_str(), &st) != 0) {
        error = path + ": " + std::strerror(errno);
        return false;
    }
    if (!S_ISREG(st.st_mode) || static_cast<uint64_t>(st.st_size) > kMaxMosaicBytes) {
        error = path + (S_ISREG(st.st_mode) ? ": larger than 256 MB" : ": not a regular file");
        return false;
    }
    std::ifstream in(path, std::ios::binary);
    std::ostringstream ss;
    ss << in.rdbuf();
    bytes = ss.str();
    if (!in || bytes.size() != static_cast<size_t>(st.st_size)) {
        error = path + ": read error";
        return false;
    }
    return true;
}

// The placement's fields, all there and sensible; "" or what is wrong.
std::string check_placement(const nlohmann::json& j, const std::string& png) {
    for (const char* key : {"top_x_m", "left_y_m", "m_per_px", "width", "height"})
        if (!j.contains(key) || !j[key].is_number()) return std::string("no number ") + key;
    if (!(j["m_per_px"].get<double>() > 0)) return "m_per_px not above 0";
    // IHDR, the first chunk, has the image's size at bytes 16..23.
    if (j["width"].get<double>() != big_endian(png, 16) ||
        j["height"].get<double>() != big_endian(png, 20))
        return "width and height are not the image's";
    return "";
}

}  // namespace

bool png_text_chunk(const std::string& png, const std::string& keyword, std::string& text,
                    std::string& error) {
    static const char kSignature[8] = {'\x89', 'P', 'N', 'G', '\r', '\n', '\x1a', '\n'};
    if (png.size() < 33 || std::memcmp(png.data(), kSignature, 8) != 0) {
        error = "not a PNG";
        return false;
    }
    // Chunks: length (4), type (4), data, CRC (4), up to IEND.
    for (size_t at = 8; at + 12 <= png.size();) {
        const size_t len = big_endian(png, at);
        const std::string type = png.substr(at + 4, 4);
        if (len > png.size() - at - 12) break;
        const std::string data = png.substr(at + 8, len);
        if (type == "tEXt" && data.compare(0, keyword.size() + 1, keyword + '\0') == 0) {
            text = data.substr(keyword.size() + 1);
            return true;
        }
        if (type == "IEND") break;
        at += 12 + len;
    }
    error = "no \"" + keyword + "\" text chunk";
    return false;
}

bool load_mosaic_file(const std::string& path, MosaicFile& out, std::string& error) {
    if (!read_whole(path, out.png, error)) return false;
    std::string text;
    if (!png_text_chunk(out.png, "suelo-mosaic", text, error)) {
        error = path + ": " + error + " (write it with suelo mosaic)";
        return false;
    }
    const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
    const std::string why =
        j.is_object() ? check_placement(j, out.png) : std::string("not a JSON object");
    if (!why.empty()) {
        error = path + ": suelo-mosaic chunk: " + why;
        return false;
    }
    out.placement = j.dump();
    return true;
}

}  // namespace suelo::station
