#include "station/station.h"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <libwebsockets.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/time.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "base/durable_file.h"
#include "base/log.h"
#include "hal/linux/clock_linux.h"
#include "hal/linux/serial_termios.h"
#include "hal/linux/stop_signals.h"
#include "hal/linux/sys.h"
#include "hal/linux/udp_socket.h"
#include "protocol/mavlink.h"
#include "protocol/signing_key.h"
#include "station/drive_control.h"
#include "station/mosaic_file.h"
#include "station/origin_policy.h"
#include "station/page_message.h"
#include "station/robot_address.h"
#include "station/telemetry_reader.h"

extern const char kStationPage[];  // station/page.html, embedded by the build

namespace suelo::station {
namespace {

using json = nlohmann::json;

uint64_t unix_us() {
    timeval tv{};
    gettimeofday(&tv, nullptr);
    return static_cast<uint64_t>(tv.tv_sec) * 1000000u + static_cast<uint64_t>(tv.tv_usec);
}

std::string endpoint_str(const hal::Endpoint& e) {
    char b[32];
    std::snprintf(b, sizeof b, "%u.%u.%u.%u:%u", e.ipv4 >> 24, (e.ipv4 >> 16) & 255,
                  (e.ipv4 >> 8) & 255, e.ipv4 & 255, e.port);
    return b;
}

std::string csv_field(const std::string& s) {
    if (s.find_first_of(",\"\n") == std::string::npos) return s;
    std::string q = "\"";
    for (char c : s)
        q += c == '"' ? std::string("\"\"") : std::string(1, c);
    return q + "\"";
}

// The IPv4 addresses the page is served on: `iface`, or for 0.0.0.0
// every address the machine has now.
std::vector<std::string> served_addresses(const std::string& iface) {
    if (iface != "0.0.0.0") return {iface};
    std::vector<std::string> out{"127.0.0.1"};
    ifaddrs* list = nullptr;
    if (getifaddrs(&list) != 0) return out;
    for (const ifaddrs* a = list; a; a = a->ifa_next) {
        if (!a->ifa_addr || a->ifa_addr->sa_family != AF_INET) continue;
        char b[INET_ADDRSTRLEN];
        const auto* in = reinterpret_cast<const sockaddr_in*>(a->ifa_addr);
        if (inet_ntop(AF_INET, &in->sin_addr, b, sizeof b)) out.push_back(b);
    }
    freeifaddrs(list);
    return out;
}

class Station final : private TelemetryReader::Sink {
  public:
    Station(const StationOptions& o, hal::StopSignals& stop_signals)
        : opt_(o), stop_signals_(stop_signals), udp_(hal::linux_sys()) {}
    ~Station();
    int start();
    void run();
    bool failed() const { return failed_; }

    // libwebsockets callbacks.
    static int http_cb(lws* wsi, lws_callback_reasons reason, void* user, void* in, size_t len);
    static int ws_cb(lws* wsi, lws_callback_reasons reason, void* user, void* in, size_t len);

  private:
    int open_links();
    int open_records();
    int open_mosaic();
    int start_server();
    int allow_origins();
    // One HTTP response: a body the station holds for its whole run.
    struct HttpSession {
        const char* body;
        size_t size;
        size_t sent;
    };
    struct Resource {
        const char* body;
        size_t size;
        const char* type;
    };
    bool resource(const char* uri, Resource& r) const;
    static int http_request(lws* wsi, HttpSession* hs, const char* uri);
    static int http_write(lws* wsi, HttpSession* hs);
    struct WsSession {
        uint64_t next;  // next outbox message to send
        bool history_sent;
        bool origin_ok;            // passed the origin check at the handshake
        bool partial;              // a frame that came in pieces is being skipped
        DriveControl::Session id;  // a page (0: not, or not yet)
    };
    static int ws_event(lws* wsi, lws_callback_reasons reason, WsSession* ws, void* in, size_t len);
    bool handshake_allowed(lws* wsi);
    void ws_established(lws* wsi, WsSession* ws);
    int ws_writeable(lws* wsi, WsSession* ws);
    void ws_receive(lws* wsi, WsSession* ws, const char* in, size_t len);
    void refuse_frame(const std::string& why);

    static void tick_cb(lws_sorted_usec_list_t* sul);
    static const lws_protocols kProtocols[];
    void tick();
    void read_udp();
    void read_serial();
    // TelemetryReader::Sink
    void pose(const Pose& p) override;
    void status(const std::string& text) override;
    void heartbeat() override { ++heartbeats_; }
    void send_command();
    void publish(const json& j);
    void on_page_message(DriveControl::Session s, const char* data, size_t len);
    std::string history_json() const;
    hal::TimeNs now() const { return clock_.now(); }

    StationOptions opt_;
    hal::StopSignals& stop_signals_;
    hal::LinuxClock clock_;
    hal::UdpSocket udp_;
    std::unique_ptr<hal::TermiosSerial> serial_;
    TelemetryReader reader_{*this};
    mavlink::SigningKey key_{};
    bool have_key_ = false;
    RobotAddress robot_{static_cast<uint8_t>(opt_.target_system)};
    lws_context* ctx_ = nullptr;
    // The 10 ms tick; the struct gets back from the list node to the station.
    struct Timer {
        lws_sorted_usec_list_t sul;
        Station* self;
    } timer_{{}, this};
    std::vector<Pose> poses_;
    std::deque<std::string> outbox_;
    uint64_t outbox_first_ = 0;
    std::string last_status_;
    hal::TimeNs last_rx_ = 0;
    hal::TimeNs last_link_msg_ = 0;
    uint64_t rx_datagrams_ = 0, heartbeats_ = 0;
    // Drive commands from the pages, and who may send them.
    OriginPolicy origins_;
    DriveControl drive_;
    DriveControl::Session next_session_ = 1;
    uint64_t commands_sent_ = 0, command_errors_ = 0;
    uint64_t refused_handshakes_ = 0, refused_frames_ = 0;
    uint64_t last_ts_ = 0;
    uint8_t cmd_seq_ = 0;
    std::string command_problem_;
    // --record-tum / --record-status: checked before the start like every
    // output, written beside the target and renamed into place at the end.
    DurableFile tum_file_, csv_file_;
    FILE* tum_ = nullptr;
    FILE* csv_ = nullptr;
    MosaicFile mosaic_;
    std::vector<std::string> csv_keys_;
    bool stopping_ = false;
    bool failed_ = false;  // an unexpected exception in the tick: exit 1
    hal::TimeNs started_ = 0;
};

const lws_protocols Station::kProtocols[] = {
    {"http", Station::http_cb, sizeof(HttpSession), 0, 0, nullptr, 0},
    {"suelo", Station::ws_cb, sizeof(WsSession), 4096, 0, nullptr, 0},
    {nullptr, nullptr, 0, 0, 0, nullptr, 0},
};

Station::~Station() {
    if (ctx_) lws_context_destroy(ctx_);
    for (DurableFile* f : {&tum_file_, &csv_file_}) {
        std::string error;
        if (f->stream() && !f->commit(error))
            std::fprintf(stderr, "suelo station: %s\n", error.c_str());
    }
}

int Station::start() {
    if (allow_origins() != 0 || open_links() != 0 || open_records() != 0 || open_mosaic() != 0)
        return 1;
    return start_server();
}

// --allow-origin, each checked to be an origin. 0, or 1 (reported).
int Station::allow_origins() {
    for (const std::string& o : opt_.allow_origins) {
        std::string error;
        if (!origins_.allow(o, error)) {
            std::fprintf(stderr, "suelo station: --allow-origin %s\n", error.c_str());
            return 1;
        }
    }
    return 0;
}

// The robot's stream (UDP, serial) and the drive key. 0, or 1 (reported).
int Station::open_links() {
    hal::Endpoint local{};
    if (hal::parse_bind_endpoint(opt_.listen.c_str(), local) != 0) {
        std::fprintf(stderr, "suelo station: --listen '%s' is not ipv4:port\n",
                     opt_.listen.c_str());
        return 1;
    }
    hal::Endpoint robot{};
    if (!opt_.robot.empty()) {
        if (hal::parse_endpoint(opt_.robot.c_str(), 14555, robot) != 0) {
            std::fprintf(stderr, "suelo station: --robot '%s' is not ipv4:port\n",
                         opt_.robot.c_str());
            return 1;
        }
        robot_.fix(robot);
    }
    if (const int r = udp_.open(local, robot); r < 0) {
        std::fprintf(stderr, "suelo station: --listen %s: %s\n", opt_.listen.c_str(),
                     std::strerror(-r));
        return 1;
    }
    if (!opt_.serial.empty()) {
        serial_ = std::make_unique<hal::TermiosSerial>(hal::linux_sys(), opt_.serial,
                                                       static_cast<unsigned>(opt_.baud));
        if (const int r = serial_->open(); r < 0) {
            std::fprintf(stderr, "suelo station: --serial %s: %s\n", opt_.serial.c_str(),
                         std::strerror(-r));
            return 1;
        }
    }
    if (!opt_.key_file.empty()) {
        std::string error;
        if (load_signing_key(opt_.key_file, key_, error) < 0) {
            std::fprintf(stderr, "suelo station: --key %s\n", error.c_str());
            return 1;
        }
        have_key_ = true;
    }
    return 0;
}

// --record-tum and --record-status. 0, or 1 (reported).
int Station::open_records() {
    std::string error;
    if (!opt_.record_tum.empty()) {
        if (!tum_file_.open(opt_.record_tum, error)) {
            std::fprintf(stderr, "suelo station: --record-tum %s\n", error.c_str());
            return 1;
        }
        tum_ = tum_file_.stream();
        std::fprintf(tum_, "# suelo station: poses as received\n# t x y z qx qy qz qw\n");
    }
    if (!opt_.record_status.empty()) {
        if (!csv_file_.open(opt_.record_status, error)) {
            std::fprintf(stderr, "suelo station: --record-status %s\n", error.c_str());
            return 1;
        }
        csv_ = csv_file_.stream();
    }
    return 0;
}

// --mosaic: read and checked once, served from memory. 0, or 1 (reported).
int Station::open_mosaic() {
    if (opt_.mosaic.empty()) return 0;
    std::string error;
    if (!load_mosaic_file(opt_.mosaic, mosaic_, error)) {
        std::fprintf(stderr, "suelo station: --mosaic %s\n", error.c_str());
        return 1;
    }
    return 0;
}

// The page and its WebSocket (libwebsockets), and the 10 ms tick. 0, or 1.
int Station::start_server() {
    hal::Endpoint http{};
    if (hal::parse_bind_endpoint(opt_.http.c_str(), http) != 0) {
        std::fprintf(stderr, "suelo station: --http '%s' is not ipv4:port\n", opt_.http.c_str());
        return 1;
    }
    lws_set_log_level(LLL_ERR, nullptr);
    lws_context_creation_info info;
    std::memset(&info, 0, sizeof info);
    const std::string iface = opt_.http.substr(0, opt_.http.rfind(':'));
    info.iface = iface == "0.0.0.0" ? nullptr : iface.c_str();
    info.protocols = kProtocols;
    info.options = LWS_SERVER_OPTION_DISABLE_IPV6 | LWS_SERVER_OPTION_VALIDATE_UTF8;
    info.user = this;
    info.port = http.port;  // 0 = any free port (read back below)
    ctx_ = lws_create_context(&info);
    if (!ctx_) {
        std::fprintf(stderr, "suelo station: --http %s: cannot listen (port in use?)\n",
                     opt_.http.c_str());
        return 1;
    }
    lws_vhost* vh = lws_get_vhost_by_name(ctx_, "default");
    const int port = vh ? lws_get_vhost_listen_port(vh) : http.port;
    for (const std::string& a : served_addresses(iface))
        origins_.add_served(a, port);
    std::printf("suelo station: http://%s:%d/  (telemetry on udp %s)\n",
                iface == "0.0.0.0" ? "127.0.0.1" : iface.c_str(), port,
                endpoint_str(udp_.local()).c_str());
    std::fflush(stdout);
    if (!have_key_)
        command_problem_ = "no signing key (--key): the robot refuses unsigned commands";
    started_ = now();
    lws_sul_schedule(ctx_, 0, &timer_.sul, tick_cb, 10 * LWS_US_PER_MS);
    return 0;
}

void Station::run() {
    while (!stopping_) {
        if (lws_service(ctx_, 0) < 0) break;
        if (opt_.duration_s > 0 &&
            now() - started_ > static_cast<hal::TimeNs>(opt_.duration_s * 1e9))
            break;
    }
}

void Station::tick_cb(lws_sorted_usec_list_t* sul) {
    Station* st = reinterpret_cast<Timer*>(sul)->self;  // sul is the Timer's first member
    // The last line of defence: an exception must not unwind through
    // libwebsockets' C frames. Nothing in the tick should throw but
    // std::bad_alloc; the station then stops (the robot's deadman stops it).
    try {
        st->tick();
    } catch (const std::exception& e) {
        LOG_ERROR("station", "stopping: %s", e.what());
        st->failed_ = st->stopping_ = true;
    }
}

void Station::tick() {
    if (stop_signals_.taken() > 0) stopping_ = true;
    read_udp();
    read_serial();
    send_command();
    const hal::TimeNs t = now();
    if (t - last_link_msg_ >= 500 * hal::kNsPerMs) {
        last_link_msg_ = t;
        const double age = last_rx_ ? 1e-9 * double(t - last_rx_) : -1;
        publish(json{{"type", "link"},
                     {"alive", last_rx_ != 0 && age < opt_.silence_s},
                     {"age", age},
                     {"robot", robot_.known() ? endpoint_str(robot_.endpoint()) : ""},
                     {"foreign", robot_.foreign()},
                     {"datagrams", rx_datagrams_},
                     {"poses", reader_.poses()},
                     {"heartbeats", heartbeats_},
                     {"commands", commands_sent_},
                     {"command_errors", command_errors_},
                     {"refused_handshakes", refused_handshakes_},
                     {"refused_frames", refused_frames_},
                     {"problem", command_problem_}});
    }
    if (!outbox_.empty()) lws_callback_on_writable_all_protocol(ctx_, &kProtocols[1]);
    lws_sul_schedule(ctx_, 0, &timer_.sul, tick_cb, 10 * LWS_US_PER_MS);  // also wakes run()
}

void Station::read_udp() {
    uint8_t buf[2048];
    hal::Endpoint from{};
    for (int i = 0; i < 256; ++i) {
        const ssize_t n = udp_.receive(buf, sizeof buf, &from);
        if (n < 0) break;  // -EAGAIN: nothing waiting
        const bool known = robot_.known();
        if (!robot_.datagram(from, buf, static_cast<size_t>(n))) continue;  // not the robot
        // Commands go to the robot's udp_bind port, learned from its stream.
        if (!known && robot_.known()) udp_.set_peer(robot_.endpoint());
        ++rx_datagrams_;
        last_rx_ = now();
        reader_.datagram(buf, static_cast<size_t>(n), last_rx_);
    }
}

void Station::read_serial() {
    if (!serial_) return;
    uint8_t buf[1024];
    for (int i = 0; i < 16; ++i) {
        const ssize_t n = serial_->read(buf, sizeof buf);
        if (n <= 0) break;
        last_rx_ = now();
        reader_.serial(buf, static_cast<size_t>(n), last_rx_);
    }
}

void Station::pose(const Pose& p) {
    poses_.push_back(p);
    if (tum_)
        std::fprintf(tum_, "%.6f %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n", p.t, p.x, p.y, p.z, p.qx,
                     p.qy, p.qz, p.qw);
    publish(json{{"type", "pose"},
                 {"t", p.t},
                 {"x", p.x},
                 {"y", p.y},
                 {"z", p.z},
                 {"roll", p.roll},
                 {"pitch", p.pitch},
                 {"yaw", p.yaw},
                 {"q", p.quality}});
}

void Station::status(const std::string& text) {
    last_status_ = text;
    publish(json{{"type", "status"}, {"text", text}});
    if (!csv_) return;
    std::map<std::string, std::string> kv;
    std::istringstream ss(text);
    std::string item;
    while (ss >> item) {
        const size_t eq = item.find('=');
        if (eq != std::string::npos) kv[item.substr(0, eq)] = item.substr(eq + 1);
    }
    if (csv_keys_.empty()) {
        std::fprintf(csv_, "station_s");
        for (const auto& e : kv) {
            csv_keys_.push_back(e.first);
            std::fprintf(csv_, ",%s", csv_field(e.first).c_str());
        }
        std::fprintf(csv_, ",line\n");
    }
    std::fprintf(csv_, "%.3f", 1e-9 * double(now() - started_));
    for (const auto& k : csv_keys_) {
        auto it = kv.find(k);
        std::fprintf(csv_, ",%s", it == kv.end() ? "" : csv_field(it->second).c_str());
    }
    std::fprintf(csv_, ",%s\n", csv_field(text).c_str());  // nothing lost: the whole line too
    std::fflush(csv_);
}

void Station::send_command() {
    int16_t x = 0, r = 0;
    if (!drive_.due(now(), x, r)) return;
    if (!have_key_ || !robot_.known()) {
        ++command_errors_;
        command_problem_ = !have_key_
                               ? "no signing key (--key): the robot refuses unsigned commands"
                               : "robot address unknown: no MAVLink telemetry yet (or --robot)";
        return;
    }
    uint8_t payload[mavlink::kMaxPayload] = {};
    auto put16 = [&](int off, int v) {
        payload[off] = static_cast<uint8_t>(v);
        payload[off + 1] = static_cast<uint8_t>(v >> 8);
    };
    put16(0, x);
    put16(6, r);
    payload[10] = static_cast<uint8_t>(opt_.target_system);
    // Signing timestamps must grow on every frame (the robot rejects replays).
    last_ts_ = std::max(last_ts_ + 1, mavlink::signing_timestamp(unix_us()));
    uint8_t frame[mavlink::kMaxFrame];
    const size_t n = mavlink::pack(frame, sizeof frame, cmd_seq_++, mavlink::kSysGroundStation,
                                   mavlink::kCompMissionPlanner, mavlink::kMsgManualControl,
                                   payload, 11, &key_, 1, last_ts_);
    if (udp_.send(frame, n) == static_cast<ssize_t>(n)) {
        ++commands_sent_;
        command_problem_.clear();
    } else {
        ++command_errors_;
    }
}

void Station::publish(const json& j) {
    outbox_.push_back(j.dump());
    while (outbox_.size() > 4096) {  // a stalled page skips ahead
        outbox_.pop_front();
        ++outbox_first_;
    }
}

// A frame from a page: a drive command (page_message.h) or a refusal.
void Station::on_page_message(DriveControl::Session s, const char* data, size_t len) {
    PageCommand c;
    std::string why;
    if (!parse_page_message(data, len, c, why)) return refuse_frame(why);
    if (!drive_.command(s, c, now())) refuse_frame("not from a page that passed the origin check");
}

void Station::refuse_frame(const std::string& why) {
    ++refused_frames_;
    LOG_WARN_RL("station", "page frame ignored: %s (%llu so far)", why.c_str(),
                static_cast<unsigned long long>(refused_frames_));
}

std::string Station::history_json() const {
    // The last 20000 poses (3.7 min at 90 Hz) as [t, x, y, z, yaw, quality].
    json h = json::array();
    const size_t from = poses_.size() > 20000 ? poses_.size() - 20000 : 0;
    for (size_t i = from; i < poses_.size(); ++i) {
        const Pose& p = poses_[i];
        h.push_back(json::array({p.t, p.x, p.y, p.z, p.yaw, p.quality}));
    }
    json j{{"type", "history"}, {"poses", h}};
    if (!last_status_.empty()) j["status"] = last_status_;
    return j.dump();
}

int write_text(lws* wsi, const std::string& s, lws_write_protocol kind) {
    std::vector<unsigned char> buf(LWS_PRE + s.size());
    std::memcpy(buf.data() + LWS_PRE, s.data(), s.size());
    const int n = lws_write(wsi, buf.data() + LWS_PRE, s.size(), kind);
    return n < static_cast<int>(s.size()) ? -1 : 0;
}

// What the page may ask for: itself, and the mosaic when there is one.
bool Station::resource(const char* uri, Resource& r) const {
    if (std::strcmp(uri, "/") == 0 || std::strcmp(uri, "/index.html") == 0) {
        r = Resource{kStationPage, std::strlen(kStationPage), "text/html; charset=utf-8"};
        return true;
    }
    if (mosaic_.png.empty()) return false;
    if (std::strcmp(uri, "/mosaic.png") == 0) {
        r = Resource{mosaic_.png.data(), mosaic_.png.size(), "image/png"};
        return true;
    }
    if (std::strcmp(uri, "/mosaic.json") == 0) {
        r = Resource{mosaic_.placement.data(), mosaic_.placement.size(), "application/json"};
        return true;
    }
    return false;
}

int Station::http_request(lws* wsi, HttpSession* hs, const char* uri) {
    const Station* st = static_cast<Station*>(lws_context_user(lws_get_context(wsi)));
    Resource r{};
    if (!st->resource(uri, r)) {
        hs->body = nullptr;
        lws_return_http_status(wsi, HTTP_STATUS_NOT_FOUND, nullptr);
        return lws_http_transaction_completed(wsi) ? -1 : 0;
    }
    *hs = HttpSession{r.body, r.size, 0};
    unsigned char buf[LWS_PRE + 512];
    unsigned char *start = buf + LWS_PRE, *p = start, *end = buf + sizeof buf - 1;
    if (lws_add_http_common_headers(wsi, HTTP_STATUS_OK, r.type, r.size, &p, end) ||
        lws_add_http_header_by_token(wsi, WSI_TOKEN_HTTP_CACHE_CONTROL,
                                     reinterpret_cast<const unsigned char*>("no-store"), 8, &p,
                                     end) ||
        lws_finalize_write_http_header(wsi, start, &p, end))
        return 1;
    lws_callback_on_writable(wsi);
    return 0;
}

// The body in pieces of up to 8 KB, one per writable callback.
int Station::http_write(lws* wsi, HttpSession* hs) {
    const size_t n = std::min<size_t>(8192, hs->size - hs->sent);
    std::vector<unsigned char> buf(LWS_PRE + n);
    std::memcpy(buf.data() + LWS_PRE, hs->body + hs->sent, n);
    const bool last = hs->sent + n >= hs->size;
    if (lws_write(wsi, buf.data() + LWS_PRE, n, last ? LWS_WRITE_HTTP_FINAL : LWS_WRITE_HTTP) !=
        static_cast<int>(n))
        return 1;
    hs->sent += n;
    if (last) return lws_http_transaction_completed(wsi) ? -1 : 0;
    lws_callback_on_writable(wsi);
    return 0;
}

int Station::http_cb(lws* wsi, lws_callback_reasons reason, void* user, void* in, size_t len) {
    auto* hs = static_cast<HttpSession*>(user);
    // The last line of defence (see tick_cb): the request ends, the station runs on.
    try {
        switch (reason) {
            case LWS_CALLBACK_FILTER_PROTOCOL_CONNECTION:
                return 1;  // a WebSocket without the page's protocol: none here
            case LWS_CALLBACK_HTTP:
                return http_request(wsi, hs, static_cast<const char*>(in));
            case LWS_CALLBACK_HTTP_WRITEABLE:
                if (!hs || !hs->body) break;
                return http_write(wsi, hs);
            default:
                break;
        }
        return lws_callback_http_dummy(wsi, reason, user, in, len);
    } catch (const std::exception& e) {
        LOG_ERROR_RL("station", "http request closed: %s", e.what());
        return -1;
    }
}

// The handshake's Origin against origin_policy.h; every refusal counted
// and logged (rate-limited: a page can retry in a loop).
bool Station::handshake_allowed(lws* wsi) {
    char origin[256];
    const bool present = lws_hdr_total_length(wsi, WSI_TOKEN_ORIGIN) > 0;
    const bool fits = present && lws_hdr_copy(wsi, origin, sizeof origin, WSI_TOKEN_ORIGIN) > 0;
    if (fits && origins_.accepts(origin)) return true;
    ++refused_handshakes_;
    LOG_WARN_RL("station", "WebSocket refused: %s (%llu so far; --allow-origin adds one)",
                !present ? "no Origin header"
                : !fits  ? "Origin too long"
                         : "a foreign Origin",
                static_cast<unsigned long long>(refused_handshakes_));
    return false;
}

void Station::ws_established(lws* wsi, WsSession* ws) {
    ws->history_sent = false;
    ws->next = outbox_first_ + outbox_.size();  // history covers the rest
    ws->partial = false;
    ws->id = next_session_++;
    drive_.opened(ws->id);
    lws_callback_on_writable(wsi);
}

int Station::ws_writeable(lws* wsi, WsSession* ws) {
    if (!ws->history_sent) {
        ws->history_sent = true;
        if (write_text(wsi, history_json(), LWS_WRITE_TEXT) < 0) return -1;
        lws_callback_on_writable(wsi);
        return 0;
    }
    if (ws->next < outbox_first_) ws->next = outbox_first_;  // fell behind
    const uint64_t end = outbox_first_ + outbox_.size();
    if (ws->next >= end) return 0;
    if (write_text(wsi, outbox_[ws->next - outbox_first_], LWS_WRITE_TEXT) < 0) return -1;
    ++ws->next;
    if (ws->next < end) lws_callback_on_writable(wsi);
    return 0;
}

// A page's frame, whole: the page's are far below the 4 KB receive
// buffer, so one in pieces (or binary) is not the page's and is skipped.
void Station::ws_receive(lws* wsi, WsSession* ws, const char* in, size_t len) {
    const bool ends = lws_is_final_fragment(wsi) && lws_remaining_packet_payload(wsi) == 0;
    if (!ends || !lws_is_first_fragment(wsi) || ws->partial) {
        ws->partial = !ends;
        if (ends) refuse_frame("a frame in pieces");
        return;
    }
    if (lws_frame_is_binary(wsi)) return refuse_frame("a binary frame");
    on_page_message(ws->id, in, len);
}

int Station::ws_event(lws* wsi, lws_callback_reasons reason, WsSession* ws, void* in, size_t len) {
    Station* st = static_cast<Station*>(lws_context_user(lws_get_context(wsi)));
    switch (reason) {
        case LWS_CALLBACK_FILTER_PROTOCOL_CONNECTION:
            if (!st->handshake_allowed(wsi)) {
                // A plain 403 tells a client why; returning 1 closes it.
                lws_return_http_status(wsi, HTTP_STATUS_FORBIDDEN, "origin not allowed");
                return 1;
            }
            if (ws) ws->origin_ok = true;
            return 0;
        case LWS_CALLBACK_ESTABLISHED:
            if (!ws || !ws->origin_ok) return -1;  // never past the filter: not a page
            st->ws_established(wsi, ws);
            return 0;
        case LWS_CALLBACK_SERVER_WRITEABLE:
            return ws && ws->id ? st->ws_writeable(wsi, ws) : 0;
        case LWS_CALLBACK_RECEIVE:
            if (ws && ws->id) st->ws_receive(wsi, ws, static_cast<const char*>(in), len);
            return 0;
        case LWS_CALLBACK_CLOSED:
            if (ws && ws->id) st->drive_.closed(ws->id, st->now());
            return 0;
        default:
            return 0;
    }
}

int Station::ws_cb(lws* wsi, lws_callback_reasons reason, void* user, void* in, size_t len) {
    // The last line of defence, not the validation (page_message.h is): an
    // exception must not unwind through libwebsockets' C frames. This
    // connection is closed; a page that drove through it stops driving.
    try {
        return ws_event(wsi, reason, static_cast<WsSession*>(user), in, len);
    } catch (const std::exception& e) {
        LOG_ERROR_RL("station", "WebSocket closed: %s", e.what());
        if (auto* ws = static_cast<WsSession*>(user); ws && ws->id) {
            Station* st = static_cast<Station*>(lws_context_user(lws_get_context(wsi)));
            st->drive_.closed(ws->id, st->now());
            ws->id = 0;
        }
        return -1;
    }
}

}  // namespace

int run_station(const StationOptions& opt) {
    // SIGINT, SIGTERM, SIGHUP are taken synchronously by the 10 ms tick.
    hal::StopSignals stop_signals;
    Station st(opt, stop_signals);
    int rc = st.start();
    if (rc == 0) st.run();
    if (st.failed()) rc = 1;
    return rc;
}

}  // namespace suelo::station
