// Writes the seed corpora of the fuzz targets (tests/fuzz/corpus/<name>/)
// with the project's own encoders: MAVLink frames from mavlink::pack and the
// firmware's Telemetry, the default configuration from print_config, frames
// from TurboJPEG and libpng, a small dataset, a route file and key files,
// the station's page frames and mosaic chunk. Run once by hand
// (`make -f mk/fuzz.mk seeds`); the seeds are committed, and the fuzz runs
// merge what they find next to them.
//   make_seeds DIR      writes DIR/<name>/seed-*
#include <png.h>
#include <sys/stat.h>
#include <turbojpeg.h>

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "firmware/config/config.h"
#include "firmware/link/telemetry.h"
#include "hal/fake/byte_pipe.h"
#include "hal/fake/loopback_datagram.h"
#include "map/map_file.h"
#include "protocol/mavlink.h"
#include "tests/fuzz/fuzz_support.h"

using namespace suelo;
using Bytes = std::vector<uint8_t>;

namespace {

std::string g_dir;

void write(const std::string& name, const std::string& file, const Bytes& b) {
    const std::string dir = g_dir + "/" + name;
    mkdir(dir.c_str(), 0755);
    FILE* f = std::fopen((dir + "/seed-" + file).c_str(), "wb");
    FUZZ_CHECK(f != nullptr);
    FUZZ_CHECK(std::fwrite(b.data(), 1, b.size(), f) == b.size());
    std::fclose(f);
}

Bytes text(const std::string& s) {
    return Bytes(s.begin(), s.end());
}

std::vector<std::string> split_lines(const std::string& s) {
    std::vector<std::string> lines;
    size_t at = 0;
    for (size_t nl; (nl = s.find('\n', at)) != std::string::npos; at = nl + 1)
        lines.push_back(s.substr(at, nl - at));
    return lines;
}

void append(Bytes& to, const Bytes& b) {
    to.insert(to.end(), b.begin(), b.end());
}

// A datagram record of the command link and telemetry reader inputs.
Bytes record(const Bytes& d) {
    Bytes r = {static_cast<uint8_t>(d.size()), static_cast<uint8_t>(d.size() >> 8)};
    append(r, d);
    return r;
}

Bytes frame(uint32_t msgid, const uint8_t* payload, size_t len, const mavlink::SigningKey* key,
            uint8_t link = 1, uint64_t ts = 0) {
    uint8_t out[mavlink::kMaxFrame];
    const size_t n =
        mavlink::pack(out, sizeof out, 7, 255, 190, msgid, payload, len, key, link, ts);
    FUZZ_CHECK(n > 0);
    return Bytes(out, out + n);
}

Bytes manual_control(int16_t x, int16_t r, uint8_t target, const mavlink::SigningKey* key,
                     uint64_t ts) {
    uint8_t p[mavlink::kMaxPayload] = {};
    p[0] = static_cast<uint8_t>(x);
    p[1] = static_cast<uint8_t>(x >> 8);
    p[6] = static_cast<uint8_t>(r);
    p[7] = static_cast<uint8_t>(r >> 8);
    p[10] = target;
    return frame(69, p, 11, key, 1, ts);
}

Bytes heartbeat(const mavlink::SigningKey* key, uint64_t ts) {
    uint8_t p[mavlink::kMaxPayload] = {};
    return frame(0, p, mavlink::encode_heartbeat(mavlink::Heartbeat{}, p), key, 1, ts);
}

void mavlink_seeds() {
    const mavlink::SigningKey key = fuzz::test_key();
    const uint64_t ts = mavlink::signing_timestamp(1'765'000'000'000'000ull);
    Bytes b = {1};  // keyed parser
    append(b, manual_control(500, 0, 1, &key, ts));
    write("mavlink", "signed-manual-control", b);
    b = {0};
    append(b, heartbeat(nullptr, 0));
    uint8_t p[mavlink::kMaxPayload] = {};
    const char* status = "t=1.0 imu=100.0Hz cam=ok";
    append(b, frame(253, p, mavlink::encode_statustext(6, status, std::strlen(status), 1, 0, p),
                    nullptr));
    mavlink::Odometry o;
    o.time_usec = 1'000'000;
    o.x = 0.01f;
    o.quality = 90;
    std::memset(p, 0, sizeof p);
    append(b, frame(331, p, mavlink::encode_odometry(o, p), nullptr));
    write("mavlink", "unsigned-stream", b);
    b = {3 | 4, 0, 0, 0, 0, 0, 0};  // keyed, signatures fixed, a minimum timestamp
    append(b, manual_control(-300, 200, 1, &key, ts));
    append(b, manual_control(0, 0, 1, &key, ts));  // replayed
    append(b, heartbeat(&key, ts + 1));
    write("mavlink", "signed-replay", b);
}

void command_link_seeds() {
    const mavlink::SigningKey key = fuzz::test_key();
    const uint64_t ts = mavlink::signing_timestamp(1'765'000'000'000'000ull);
    Bytes b = {1};
    append(b, record(manual_control(500, 0, 1, &key, ts)));
    append(b, record(manual_control(0, -500, 1, &key, ts + 1)));
    append(b, record(manual_control(0, 0, 2, &key, ts + 2)));  // another robot
    append(b, record(heartbeat(&key, ts + 3)));
    write("command_link", "signed", b);
    b = {0};
    append(b, record(manual_control(1000, 1000, 1, nullptr, 0)));
    write("command_link", "no-key", b);
    b = {1 | 2 | 4, 0, 0, 0, 0, 0, 1};  // fixed signatures, a minimum timestamp
    Bytes two = manual_control(1000, 0, 1, &key, ts);
    append(two, manual_control(-1000, 0, 1, &key, ts + 1));
    append(b, record(two));
    append(b, record(manual_control(200, 0, 1, nullptr, 0)));  // unsigned
    write("command_link", "fixed-signatures", b);
}

void config_seeds() {
    char* buf = nullptr;
    size_t len = 0;
    FILE* f = open_memstream(&buf, &len);
    print_config(Config{}, f);
    std::fclose(f);
    // Every key with its default, without the comments (`suelo config
    // --print` less its documentation, which is not worth fuzzing).
    std::string all;
    for (const std::string& line : split_lines(std::string(buf, len)))
        if (!line.empty() && line[0] != '#') all += line + "\n";
    write("config", "all-keys", text(all));
    std::free(buf);
    write("config", "robot",
          text("[camera]\ndevice = /dev/video2\nwidth = 320\nheight = 240\n"
               "[motors]\nenabled = true\nin1_line = 17\npwm = software\n"
               "[telemetry]\nudp_peer = 192.168.1.20:14550\nsigning_key_file = "
               "/var/lib/suelo/mavlink.key\nsystem_id = 3\n"
               "[imu]\ngyro_address = 0x6a\n"));
    write("config", "errors",
          text("[vo]\npatch_size = 64\nsearch_area = 32\nunknown = 1\n[vo]\npatch_size = 2\n"
               "just text\n"));
}

const char kYaml[] =
    "sensor_type: camera\n"
    "T_BS:\n  cols: 4\n  rows: 4\n"
    "  data: [0.0, -1.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 1.0]\n"
    "rate_hz: 90\nresolution: [640, 480]\ncamera_model: pinhole\n"
    "intrinsics: [420.0, 420.0, 319.5, 239.5]\ndistortion_model: radial-tangential\n"
    "distortion_coefficients: [0.01, -0.002, 0.0, 0.0]\nheight_above_floor_m: 0.05\n";

void dataset_seeds() {
    std::string s = kYaml;
    s += "%%\n#timestamp [ns],filename\n1000000000,1000000000.jpg\n1011111111,1011111111.jpg\n"
         "1022222222,1022222222.png\n";
    s += "%%\n#timestamp [ns],w_x,w_y,w_z,a_x,a_y,a_z\n1000000000,0.01,0.0,-0.02,0.1,0.0,9.81\n"
         "1010000000,0.01,0.0,-0.02,nan,nan,nan\n";
    s += "%%\n#timestamp [ns],m_x,m_y,m_z\n1000000000,0.2,0.0,-0.4\n";
    s += "%%\n#timestamp,p_x,p_y,p_z,q_w,q_x,q_y,q_z,v_x,v_y,v_z,b_w_x,b_w_y,b_w_z,b_a_x,b_a_y,"
         "b_a_z\n1000000000,0,0,0,1,0,0,0,0,0,0,0,0,0,0,0,0\n1010000000,0.001,0,0,1,0,0,0,0,0,0,0,"
         "0,0,0,0,0\n";
    write("dataset", "full", text(s));
    s = kYaml;
    s += "%%\n1000000000,a.jpg\n999,b.jpg\n1000000001,\n1000000002,c.jpg,extra\n1000000003,d.jpg\n";
    write("dataset", "bad-rows-no-imu", text(s));
}

// A 64 x 48 texture, grey or RGB.
Bytes image(int w, int h, int channels) {
    Bytes img(static_cast<size_t>(w) * h * channels);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < channels; ++c)
                img[(static_cast<size_t>(y) * w + x) * channels + c] = static_cast<uint8_t>(
                    128 + 60 * std::sin(0.4 * x + c) * std::cos(0.3 * y) + ((x * 7 + y * 13) % 17));
    return img;
}

Bytes jpeg(int w, int h, int channels, int subsamp, int flags) {
    tjhandle tj = tjInitCompress();
    unsigned char* out = nullptr;
    unsigned long size = 0;
    const Bytes img = image(w, h, channels);
    FUZZ_CHECK(tjCompress2(tj, img.data(), w, 0, h, channels == 1 ? TJPF_GRAY : TJPF_RGB, &out,
                           &size, subsamp, 75, flags) == 0);
    Bytes b(out, out + size);
    tjFree(out);
    tjDestroy(tj);
    return b;
}

Bytes png(int w, int h, png_uint_32 format) {
    png_image pi;
    std::memset(&pi, 0, sizeof pi);
    pi.version = PNG_IMAGE_VERSION;
    pi.width = w;
    pi.height = h;
    pi.format = format;
    const Bytes img = image(w, h, PNG_IMAGE_PIXEL_SIZE(format));
    png_alloc_size_t size = 0;
    FUZZ_CHECK(png_image_write_to_memory(&pi, nullptr, &size, 0, img.data(), 0, nullptr));
    Bytes b(size);
    FUZZ_CHECK(png_image_write_to_memory(&pi, b.data(), &size, 0, img.data(), 0, nullptr));
    b.resize(size);
    return b;
}

void image_seeds() {
    write("mjpeg", "grey-64x48", jpeg(64, 48, 1, TJSAMP_GRAY, 0));
    write("mjpeg", "rgb420-64x48", jpeg(64, 48, 3, TJSAMP_420, 0));
    write("mjpeg", "progressive-64x48", jpeg(64, 48, 1, TJSAMP_GRAY, TJFLAG_PROGRESSIVE));
    write("mjpeg", "grey-24x16", jpeg(24, 16, 1, TJSAMP_GRAY, 0));
    write("png", "grey-64x48", png(64, 48, PNG_FORMAT_GRAY));
    write("png", "rgba-64x48", png(64, 48, PNG_FORMAT_RGBA));
    write("png", "grey16-64x48", png(64, 48, PNG_FORMAT_LINEAR_Y));
    write("png", "grey-24x16", png(24, 16, PNG_FORMAT_GRAY));
}

// The robot's stream as the firmware's Telemetry writes it, in both formats.
void telemetry_reader_seeds() {
    hal::LoopbackLink link(256);
    hal::BytePipe pipe(65536);
    TelemetryParams tp;
    tp.udp_format = StreamFormat::kBoth;
    tp.serial_format = StreamFormat::kBoth;
    Telemetry tel(tp, &link.a(), &pipe.a());
    tel.heartbeat(true);
    for (int i = 0; i < 3; ++i) {
        fusion::PoseSample p;
        p.t = 1'000'000'000 + i * 50'000'000;
        p.x = 0.01 * i;
        p.yaw = 0.1 * i;
        p.qz = std::sin(p.yaw / 2);
        p.qw = std::cos(p.yaw / 2);
        p.inliers = 40;
        p.valid_increment = true;
        tel.pose(p);
    }
    tel.status(
        "t=1.1 imu=100.0Hz/p99=70us/ovr=0/miss=0 frame=90.0Hz frames=99 calib=done cam=ok "
        "cmd=signed cmd_ok=0 v=0.000 w=0.000",
        6);
    tel.flush();
    Bytes udp = {0};
    uint8_t buf[4096];
    ssize_t n;
    while ((n = link.b().receive(buf, sizeof buf, nullptr)) > 0) {
        udp.push_back(5);  // 50 ms apart
        append(udp, record(Bytes(buf, buf + n)));
    }
    write("telemetry_reader", "udp-both", udp);
    Bytes serial = {1};
    Bytes stream;
    while ((n = pipe.b().read(buf, sizeof buf)) > 0)
        stream.insert(stream.end(), buf, buf + n);
    for (size_t at = 0; at < stream.size(); at += 200) {  // reads of 200 bytes
        serial.push_back(1);
        append(serial, record(Bytes(stream.begin() + at,
                                    stream.begin() + std::min(stream.size(), at + 200))));
    }
    write("telemetry_reader", "serial-both", serial);
    Bytes lines = {0, 0};
    append(lines, record(text("P 1.000000 0.010000 0.000000 0.000000 0.000 0.000 5.730 62\n")));
    lines.push_back(0);
    append(lines, record(text("S t=1 imu=100.0Hz cam=ok\n")));
    write("telemetry_reader", "text", lines);
}

void file_seeds() {
    write("route", "rect",
          text("# the thesis's rectangle, metres\n0 0\n0.20 0\n0.20 0.12\n0 0.12\n0 0\n"));
    write("route", "blank-lines", text("\n  \t\n1e-1 -2.5e-2   # a comment\n\r\n-0.1 0\n"));
    const mavlink::SigningKey key = fuzz::test_key();
    std::string hex;
    for (uint8_t b : key.secret) {
        char h[3];
        std::snprintf(h, sizeof h, "%02x", b);
        hex += h;
    }
    write("signing_key", "keygen", text(hex + "\n"));
    std::string upper = hex;
    for (char& c : upper)
        c = static_cast<char>(std::toupper(c));
    write("signing_key", "upper-crlf", text(upper + "\r\n"));
    write("signing_key", "short", text(hex.substr(0, 63) + "\n"));
}

// Floor maps as save_map writes them: one keyframe of the smallest grid,
// not described (an older map saved again), and three of a larger one,
// described (one repeating).
void map_seeds() {
    const char* names[] = {"one-keyframe", "three-keyframes"};
    for (int v = 0; v < 2; ++v) {
        map::SavedMap m;
        m.grid.cells = v == 0 ? 8 : 16;
        m.grid.resolution_m = 0.0005;
        m.grid.centre_x = 0.012;
        for (int k = 0; k < (v == 0 ? 1 : 3); ++k) {
            map::SavedKeyframe kf;
            kf.t_ns = 1000000000LL * k;
            kf.pose = Se2{0.008 * k, -0.001 * k, 0.1 * k};
            map::FloorImage grey;
            for (int i = 0; i < m.grid.cells * m.grid.cells; ++i)
                grey.pixels.push_back(static_cast<uint8_t>(i * 37 + k));
            map::pack_floor(grey, kf.image);
            kf.described = v == 1;
            kf.repetitive = v == 1 && k == 1;
            for (size_t i = 0; kf.described && i < kf.descriptor.size(); ++i)
                kf.descriptor[i] = static_cast<int8_t>(static_cast<int>(i * 11 + k) % 127 - 63);
            m.keyframes.push_back(kf);
        }
        const std::string tmp = g_dir + "/map.tmp";
        std::string error;
        FUZZ_CHECK(map::save_map(tmp, m, error) == 0);
        FILE* f = std::fopen(tmp.c_str(), "rb");
        FUZZ_CHECK(f != nullptr);
        Bytes b;
        for (int c; (c = std::fgetc(f)) != EOF;)
            b.push_back(static_cast<uint8_t>(c));
        std::fclose(f);
        std::remove(tmp.c_str());
        write("map_file", names[v], b);
    }
}

// The station's page frames as page.html sends them, and the mosaic's
// placement chunk as suelo mosaic writes it (app/laptop/mosaic_runner.cpp), for
// an image of 335 x 289 px (the size in the input's first four bytes).
void station_seeds() {
    write("page_message", "drive", text(R"({"type":"drive","x":0.5,"r":0})"));
    write("page_message", "turn", text(R"({"type":"drive","x":0,"r":-0.35})"));
    write("page_message", "stop", text(R"({"type":"stop"})"));
    const std::string size("\x01\x4f\x01\x21", 4);
    write("mosaic_chunk", "suelo-mosaic",
          text(size +
               R"({"top_x_m":0.0168326164,"left_y_m":0.0168304721,"m_per_px":0.0001,"width":335,)"
               R"("height":289,"poses":"file","frames":45,"residual":6.690})"));
    write("mosaic_chunk", "bare",
          text(size + R"({"top_x_m":0,"left_y_m":0,"m_per_px":1e-06,"width":335,"height":289})"));
}

}  // namespace

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: make_seeds DIR\n");
        return 2;
    }
    g_dir = argv[1];
    mkdir(g_dir.c_str(), 0755);
    mavlink_seeds();
    command_link_seeds();
    config_seeds();
    dataset_seeds();
    image_seeds();
    telemetry_reader_seeds();
    file_seeds();
    map_seeds();
    station_seeds();
    return 0;
}
