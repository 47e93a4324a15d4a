// The station end to end on loopback: `suelo sim` (real clock, no route)
// streams to `suelo station`; Debian's chromium, driven by
// tests/node/station_check.js, loads the page, sees the trajectory grow,
// holds "forward", and the simulated robot moves; a screenshot is saved
// under build/; the floor mosaic it serves is drawn under the trajectory.
// Then the station's recordings are checked, and the mosaic's endpoints.
// And its door, from outside as an attacker's page would knock: the
// WebSocket handshake's Origin, malformed drive frames, a page that goes.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <pty.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "protocol/mavlink.h"
#include "tests/support/cmocka.h"
#include "tests/support/dataset.h"
#include "tests/support/util.h"

using namespace suelo;
using test::contains;

namespace {

// Starts `cmd` (through sh) with output to `log`; returns its pid.
pid_t spawn(const std::string& cmd, const std::string& log) {
    const pid_t pid = fork();
    if (pid == 0) {
        setpgid(0, 0);
        execl("/bin/sh", "sh", "-c", ("exec " + cmd + " > " + log + " 2>&1").c_str(),
              static_cast<char*>(nullptr));
        _exit(127);
    }
    return pid;
}

// Waits up to `seconds` for the process to exit; returns its exit code
// (or -1 on timeout, -2 when killed by a signal).
int wait_exit(pid_t pid, double seconds) {
    const auto until = std::chrono::steady_clock::now() +
                       std::chrono::milliseconds(static_cast<int>(seconds * 1000));
    for (;;) {
        int st = 0;
        if (waitpid(pid, &st, WNOHANG) == pid) return WIFEXITED(st) ? WEXITSTATUS(st) : -2;
        if (std::chrono::steady_clock::now() > until) return -1;
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
}

std::string wait_for_line(const std::string& log, const std::string& needle, double seconds) {
    for (int i = 0; i < static_cast<int>(seconds * 20); ++i) {
        std::istringstream in(test::read_file(log));
        std::string line;
        while (std::getline(in, line))
            if (line.find(needle) != std::string::npos) return line;
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return "";
}

// `suelo station` with the page and telemetry on free loopback ports,
// recording what it receives into dir; where it listens, from its banner.
struct Station {
    pid_t pid = -1;
    std::string log, url, udp;
};

Station start_station(const std::string& suelo, const test::TempDir& dir, const std::string& args) {
    Station st;
    st.log = dir.file("station.log");
    st.pid = spawn(suelo + " station --listen 127.0.0.1:0 --http 127.0.0.1:0 " + args, st.log);
    const std::string banner = wait_for_line(st.log, "suelo station: http://", 10);
    assert_true(!banner.empty());
    const size_t u = banner.find("http://"), sp = banner.find(' ', u);
    st.url = banner.substr(u, sp - u);
    const size_t at = banner.find("udp ");
    st.udp = banner.substr(at + 4, banner.find(')', at) - at - 4);
    std::printf("# station %s, telemetry %s\n", st.url.c_str(), st.udp.c_str());
    return st;
}

// The simulated robot on the real clock, standing still until the page
// drives it, streaming to the station at `udp`; its pid.
pid_t start_sim(const std::string& suelo, const test::TempDir& dir, const std::string& udp,
                const std::string& key, const std::string& log) {
    test::write_file(dir.file("sim.conf"),
                     "[camera]\nwidth = 320\nheight = 240\nfx = 210\nfy = 210\ncx = 159.5\n"
                     "cy = 119.5\n[vo]\nmax_patches = 32\n[sim]\ntexture_size = 2048\n"
                     "texel_mm = 0.2\nfeature_mm = 0.8\n[telemetry]\nudp_peer = " +
                         udp + "\nudp_bind = 127.0.0.1:0\nudp_format = both\n" +
                         "signing_key_file = " + key + "\n[scheduler]\nlock_memory = false\n");
    return spawn(suelo + " sim --route none --realtime --duration 120 " + "--config " +
                     dir.file("sim.conf") + " --truth " + dir.file("truth.tum") + " --trajectory " +
                     dir.file("est.tum"),
                 log);
}

// What tests/node/station_check.js printed and its exit status, and the
// simulator's exit code: the script says when to stop the robot (its
// trajectories are written then), so the page sees it fall silent.
struct BrowserRun {
    std::string out;
    int node_rc = -1;
    int sim_rc = -3;
};

BrowserRun run_browser(const std::string& node_dir, const std::string& url, const std::string& shot,
                       const std::string& compare, pid_t sim) {
    const std::string cmd = "node " + node_dir + "/station_check.js " + url + " " + shot + " " +
                            compare + " mosaic 2>&1";
    BrowserRun run;
    FILE* p = popen(cmd.c_str(), "r");
    assert_non_null(p);
    char buf[4096];
    while (fgets(buf, sizeof buf, p)) {
        run.out += buf;
        if (std::strncmp(buf, "READY_FOR_SILENCE", 17) == 0) {
            // Stop the robot (it writes its trajectories): the page must notice.
            kill(sim, SIGTERM);
            run.sim_rc = wait_exit(sim, 20);
        }
    }
    run.node_rc = pclose(p);
    std::printf("# browser: %s", run.out.c_str());
    if (run.sim_rc == -3) {  // the browser failed before that point
        kill(sim, SIGTERM);
        run.sim_rc = wait_exit(sim, 20);
    }
    return run;
}

// The value of "key": in the browser's JSON output (-1 when absent).
double json_number(const std::string& out, const char* key) {
    const std::string k = std::string("\"") + key + "\":";
    const size_t i = out.find(k);
    return i == std::string::npos ? -1.0 : std::atof(out.c_str() + i + k.size());
}

// What the browser saw: the page, the link, the comparison trajectory, the
// silence at the end; the trajectory grew and the robot moved forward.
void check_what_the_browser_saw(const std::string& out) {
    assert_true(contains(out, "\"ok\":true"));
    assert_true(contains(out, "\"title\":\"suelo station\""));
    assert_true(contains(out, "\"link_text\":\"robot alive\""));
    assert_true(contains(out, "\"status_has_cmd\":true"));
    assert_true(contains(out, "\"compare_poses\":3"));
    assert_true(contains(out, "1 unreadable lines skipped"));
    assert_true(contains(out, "\"silent_text\":\"robot silent for"));
    assert_true(json_number(out, "poses_after") > json_number(out, "poses_before") + 10);
    assert_true(json_number(out, "moved_m") > 0.03);  // 2 s at up to 7.5 cm/s
    assert_true(json_number(out, "x_end") > json_number(out, "x_start") + 0.03);
    assert_true(json_number(out, "commands") >= 10);
    assert_true(json_number(out, "mosaic_width") > 300);  // the page drew the mosaic
}

// A floor mosaic of a small recording (suelo mosaic, by its true poses).
std::string make_mosaic(const std::string& suelo, const test::TempDir& dir) {
    test::DriveSpec d;
    d.duration_s = 0.5;
    const test::WrittenDataset w = test::write_dataset(dir.file("floor"), d);
    std::string tum;
    for (size_t k = 0; k < w.t.size(); ++k) {
        char line[160];
        std::snprintf(line, sizeof line, "%.9f %.9f %.9f 0 0 0 %.9f %.9f\n", w.t[k], w.truth[k].x,
                      w.truth[k].y, std::sin(w.truth[k].yaw / 2), std::cos(w.truth[k].yaw / 2));
        tum += line;
    }
    test::write_file(dir.file("floor.tum"), tum);
    const std::string png = dir.file("floor.png");
    assert_int_equal(system((suelo + " mosaic " + dir.file("floor") + " --trajectory " +
                             dir.file("floor.tum") + " --out " + png + " > /dev/null 2>&1")
                                .c_str()),
                     0);
    return png;
}

// GET `path` from the station at `url` (http://127.0.0.1:PORT/): the status
// code and the body.
int http_get(const std::string& url, const std::string& path, std::string& body) {
    const int port = std::atoi(url.c_str() + url.rfind(':') + 1);
    const int fd = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    assert_int_equal(connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    const std::string req = "GET " + path + " HTTP/1.0\r\nHost: localhost\r\n\r\n";
    assert_int_equal(write(fd, req.data(), req.size()), static_cast<ssize_t>(req.size()));
    std::string reply;
    char buf[65536];
    for (ssize_t n; (n = read(fd, buf, sizeof buf)) > 0;)
        reply.append(buf, static_cast<size_t>(n));
    close(fd);
    const size_t head = reply.find("\r\n\r\n");
    body = head == std::string::npos ? "" : reply.substr(head + 4);
    return std::atoi(reply.c_str() + reply.find(' ') + 1);
}

// The farthest forward the simulator's truth went.
double max_truth_x(const std::string& truth_tum) {
    std::istringstream truth(test::read_file(truth_tum));
    std::string line;
    double max_x = 0;
    while (std::getline(truth, line)) {
        if (line.empty() || line[0] == '#') continue;
        double t, x;
        if (std::sscanf(line.c_str(), "%lf %lf", &t, &x) == 2 && x > max_x) max_x = x;
    }
    return max_x;
}

// The station recorded the poses and the status messages.
void check_station_recordings(const test::TempDir& dir) {
    const std::string tum = test::read_file(dir.file("station.tum"));
    assert_true(std::count(tum.begin(), tum.end(), '\n') > 50);
    const std::string csv = test::read_file(dir.file("status.csv"));
    assert_true(csv.rfind("station_s,", 0) == 0);
    assert_true(contains(csv, ",frames,"));
    assert_true(contains(csv, ",line\n"));
    assert_true(std::count(csv.begin(), csv.end(), '\n') >= 3);
}

// A WebSocket client for the tests (the station's side is libwebsockets):
// the handshake's status line, and masked text frames.
struct WsClient {
    int fd = -1;
    std::string status;  // "HTTP/1.1 101 Switching Protocols", "HTTP/1.0 403 Forbidden"
    ~WsClient() {
        if (fd >= 0) close(fd);
    }
};

int connect_loopback(int port) {
    const int fd = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    assert_int_equal(connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    timeval tv{5, 0};
    setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    return fd;
}

int port_of(const std::string& url) {
    return std::atoi(url.c_str() + url.rfind(':') + 1);
}

// Opens the page's WebSocket with this Origin ("": none).
void ws_open(WsClient& ws, const std::string& url, const std::string& origin) {
    ws.fd = connect_loopback(port_of(url));
    std::string req = "GET /ws HTTP/1.1\r\nHost: " + url.substr(7, url.size() - 8) +
                      "\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                      "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n"
                      "Sec-WebSocket-Protocol: suelo\r\n";
    if (!origin.empty()) req += "Origin: " + origin + "\r\n";
    req += "\r\n";
    assert_int_equal(write(ws.fd, req.data(), req.size()), static_cast<ssize_t>(req.size()));
    std::string reply;
    char c;
    while (reply.find("\r\n\r\n") == std::string::npos && read(ws.fd, &c, 1) == 1)
        reply += c;
    ws.status = reply.substr(0, reply.find("\r\n"));
}

void ws_text(const WsClient& ws, const std::string& text) {
    assert_true(text.size() < 126);
    const uint8_t mask[4] = {0x12, 0x34, 0x56, 0x78};
    std::string f{'\x81', static_cast<char>(0x80 | text.size())};
    f.append(reinterpret_cast<const char*>(mask), 4);
    for (size_t i = 0; i < text.size(); ++i)
        f += static_cast<char>(text[i] ^ mask[i % 4]);
    // The station may have closed a refused connection already.
    (void)!send(ws.fd, f.data(), f.size(), MSG_NOSIGNAL);
}

// The robot's side of the command link: a UDP socket on loopback that
// collects MANUAL_CONTROL's x with the time it came.
struct FakeRobot {
    int fd = -1, port = 0;
    struct Command {
        std::chrono::steady_clock::time_point at;
        int x;
    };
    std::vector<Command> got;
    FakeRobot() {
        fd = socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK, 0);
        sockaddr_in a{};
        a.sin_family = AF_INET;
        a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        assert_int_equal(bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
        socklen_t len = sizeof a;
        getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
        port = ntohs(a.sin_port);
    }
    ~FakeRobot() { close(fd); }
    // Reads what arrives for `seconds`.
    void listen(double seconds) {
        const auto until = std::chrono::steady_clock::now() +
                           std::chrono::milliseconds(static_cast<int>(seconds * 1000));
        uint8_t f[600];
        while (std::chrono::steady_clock::now() < until) {
            const ssize_t n = recv(fd, f, sizeof f, 0);
            if (n <= 0) {
                std::this_thread::sleep_for(std::chrono::milliseconds(5));
                continue;
            }
            if (n < 23 || f[0] != mavlink::kStx || f[7] != mavlink::kMsgManualControl) continue;
            uint8_t payload[mavlink::kMaxPayload] = {};
            std::memcpy(payload, f + mavlink::kHeaderLen, f[1]);
            mavlink::ManualControl mc;
            assert_true(mavlink::decode_manual_control(payload, sizeof payload, mc));
            got.push_back({std::chrono::steady_clock::now(), mc.x});
        }
    }
};

bool alive(pid_t pid) {
    return waitpid(pid, nullptr, WNOHANG) == 0;
}

}  // namespace

static void test_station_against_the_simulator_in_chromium(void**) {
    const char* suelo = getenv("SUELO_CMD");
    const char* node_dir = getenv("SUELO_NODE_DIR");
    assert_non_null(suelo);
    assert_non_null(node_dir);
    test::TempDir dir;
    const std::string key = dir.file("key");
    assert_int_equal(system((std::string(suelo) + " keygen " + key + " > /dev/null").c_str()), 0);

    const std::string mosaic = make_mosaic(suelo, dir);
    const Station station =
        start_station(suelo, dir,
                      "--key " + key + " --record-tum " + dir.file("station.tum") +
                          " --record-status " + dir.file("status.csv") + " --mosaic " + mosaic);
    const std::string sim_log = dir.file("sim.log");
    const pid_t sim = start_sim(suelo, dir, station.udp, key, sim_log);

    // The browser: a screenshot next to the binary (without a wrapper), and
    // a trajectory to compare with: a 10 cm line, a bad line skipped.
    std::string shot = std::string(suelo);
    shot = shot.substr(shot.rfind(' ') + 1);
    shot = shot.substr(0, shot.rfind('/')) + "/station.png";
    test::write_file(dir.file("compare.tum"),
                     "# t x y z qx qy qz qw\n0 0 0 0 0 0 0 1\n1 0.05 0 0 0 0 0 1\nbad line\n"
                     "2 0.10 0 0 0 0 0 1\n");
    const BrowserRun run = run_browser(node_dir, station.url, shot, dir.file("compare.tum"), sim);
    kill(station.pid, SIGTERM);
    const int st_rc = wait_exit(station.pid, 10);
    std::printf("# sim exit %d, station exit %d\n", run.sim_rc, st_rc);
    if (run.sim_rc != 0) std::printf("# sim log:\n%s\n", test::read_file(sim_log).c_str());
    if (st_rc != 0) std::printf("# station log:\n%s\n", test::read_file(station.log).c_str());
    assert_int_equal(WEXITSTATUS(run.node_rc), 0);
    check_what_the_browser_saw(run.out);
    assert_int_equal(run.sim_rc, 0);
    assert_int_equal(st_rc, 0);
    assert_true(max_truth_x(dir.file("truth.tum")) > 0.03);  // the truth agrees: it went forward
    check_station_recordings(dir);
    assert_true(test::read_file(shot).size() > 10000);  // a real PNG
}

// The mosaic's endpoints: the PNG as written, its placement from the text
// chunk; none without --mosaic; a file that is no mosaic refused.
static void test_station_serves_the_mosaic(void**) {
    const char* suelo = getenv("SUELO_CMD");
    assert_non_null(suelo);
    test::TempDir dir;
    const std::string png = make_mosaic(suelo, dir);
    Station st = start_station(suelo, dir, "--mosaic " + png);
    std::string body;
    assert_int_equal(http_get(st.url, "/mosaic.png", body), 200);
    assert_true(body == test::read_file(png));
    assert_int_equal(http_get(st.url, "/mosaic.json", body), 200);
    std::printf("# /mosaic.json: %s\n", body.c_str());
    assert_true(contains(body, "\"m_per_px\":0.0001"));  // 40 mm up at f = 400
    assert_true(contains(body, "\"top_x_m\":"));
    assert_int_equal(http_get(st.url, "/", body), 200);
    assert_true(contains(body, "/mosaic.json"));
    kill(st.pid, SIGTERM);
    assert_int_equal(wait_exit(st.pid, 10), 0);
    // Without --mosaic there is none to serve.
    const test::TempDir plain;
    st = start_station(suelo, plain, "");
    assert_int_equal(http_get(st.url, "/mosaic.json", body), 404);
    kill(st.pid, SIGTERM);
    assert_int_equal(wait_exit(st.pid, 10), 0);
    // A PNG cut after its header: libpng finds it truncated.
    test::write_file(dir.file("cut.png"), test::read_file(png).substr(0, 33));
    const test::CommandResult r = test::run_suelo("station --mosaic " + dir.file("cut.png"));
    assert_int_equal(r.exit_code, 1);
    assert_true(contains(r.output, "cut.png: not a valid PNG: truncated"));
}

// Issue 24.3: any web page could drive the robot: the WebSocket took a
// handshake with Origin http://evil.example. Now only the page's own
// origin (and localhost for 127.0.0.1) and --allow-origin's get in.
static void test_station_refuses_a_foreign_origin(void**) {
    const char* suelo = getenv("SUELO_CMD");
    assert_non_null(suelo);
    const test::TempDir dir;
    Station st = start_station(suelo, dir, "--allow-origin http://laptop.example:9000");
    const std::string own = st.url.substr(0, st.url.size() - 1);  // no trailing '/'
    const std::string localhost = "http://localhost:" + std::to_string(port_of(st.url));
    struct Case {
        std::string origin;
        const char* status;
    };
    const Case cases[] = {
        {"http://evil.example", "HTTP/1.0 403 Forbidden"},
        {"", "HTTP/1.0 403 Forbidden"},  // no Origin header
        {"http://evil.example:" + std::to_string(port_of(st.url)), "HTTP/1.0 403 Forbidden"},
        {own, "HTTP/1.1 101 Switching Protocols"},
        {localhost, "HTTP/1.1 101 Switching Protocols"},
        {"http://laptop.example:9000", "HTTP/1.1 101 Switching Protocols"},
    };
    for (const Case& c : cases) {
        WsClient ws;
        ws_open(ws, st.url, c.origin);
        std::printf("# Origin '%s': %s\n", c.origin.c_str(), ws.status.c_str());
        assert_string_equal(ws.status.c_str(), c.status);
    }
    kill(st.pid, SIGTERM);
    assert_int_equal(wait_exit(st.pid, 10), 0);
    assert_true(contains(test::read_file(st.log), "WebSocket refused: a foreign Origin"));
    assert_true(contains(test::read_file(st.log), "WebSocket refused: no Origin header"));
    // A value that is no origin is refused at start.
    const test::CommandResult r = test::run_suelo(
        "station --http 127.0.0.1:0 --listen 127.0.0.1:0 "
        "--allow-origin evil.example");
    assert_int_equal(r.exit_code, 1);
    assert_true(contains(r.output, "--allow-origin 'evil.example' is not an origin"));
}

// Issue 24.3: `{"type":5}`, `"x":"1"`, `"x":null` and `"r":[1]` each aborted
// the station (rc 134). They are ignored and counted; the station runs on,
// drives on the page's next good frame, and a refused connection's frames
// never reach the robot.
static void test_station_survives_malformed_drive_frames(void**) {
    const char* suelo = getenv("SUELO_CMD");
    assert_non_null(suelo);
    const test::TempDir dir;
    const std::string key = dir.file("key");
    assert_int_equal(system((std::string(suelo) + " keygen " + key + " > /dev/null").c_str()), 0);
    FakeRobot robot;
    Station st = start_station(suelo, dir,
                               "--key " + key + " --robot 127.0.0.1:" + std::to_string(robot.port));
    {
        WsClient evil;
        ws_open(evil, st.url, "http://evil.example");
        ws_text(evil, R"({"type":"drive","x":1,"r":0})");
    }
    WsClient page;
    ws_open(page, st.url, st.url.substr(0, st.url.size() - 1));
    assert_string_equal(page.status.c_str(), "HTTP/1.1 101 Switching Protocols");
    for (const char* frame :
         {R"({"type":5})", R"({"type":"drive","x":"1","r":0})",
          R"({"type":"drive","x":null,"r":0})", R"({"type":"drive","x":0,"r":[1]})"})
        ws_text(page, frame);
    robot.listen(0.6);
    assert_true(alive(st.pid));
    assert_int_equal(robot.got.size(), 0);  // neither the evil page nor the bad frames drove
    ws_text(page, R"({"type":"drive","x":0.5,"r":0})");
    robot.listen(0.3);
    assert_true(alive(st.pid));
    assert_true(!robot.got.empty());
    assert_int_equal(robot.got.front().x, 500);
    kill(st.pid, SIGTERM);
    assert_int_equal(wait_exit(st.pid, 10), 0);
    const std::string log = test::read_file(st.log);
    std::printf("# station log:\n%s", log.c_str());
    assert_true(contains(log, "page frame ignored: no \"type\" string (1 so far)"));
    assert_true(contains(log, "page frame ignored: \"x\" is string, not a number (2 so far)"));
    assert_true(contains(log, "page frame ignored: \"x\" is null, not a number (3 so far)"));
    assert_true(contains(log, "page frame ignored: nested deeper than 1 (4 so far)"));
}

// A page drives, then goes away without letting go (tab closed, network
// lost): the station sends zeros at once, for a second, then nothing.
static void test_station_stops_driving_when_the_page_disconnects(void**) {
    const char* suelo = getenv("SUELO_CMD");
    assert_non_null(suelo);
    const test::TempDir dir;
    const std::string key = dir.file("key");
    assert_int_equal(system((std::string(suelo) + " keygen " + key + " > /dev/null").c_str()), 0);
    FakeRobot robot;
    Station st = start_station(suelo, dir,
                               "--key " + key + " --robot 127.0.0.1:" + std::to_string(robot.port));
    auto page = std::make_unique<WsClient>();
    ws_open(*page, st.url, st.url.substr(0, st.url.size() - 1));
    assert_string_equal(page->status.c_str(), "HTTP/1.1 101 Switching Protocols");
    for (int i = 0; i < 5; ++i) {
        ws_text(*page, R"({"type":"drive","x":-0.25,"r":0})");
        robot.listen(0.1);
    }
    assert_true(!robot.got.empty());
    assert_int_equal(robot.got.back().x, -250);
    const size_t driving = robot.got.size();
    page.reset();  // the connection closes, no stop sent
    const auto gone = std::chrono::steady_clock::now();
    robot.listen(2.5);
    kill(st.pid, SIGTERM);
    assert_int_equal(wait_exit(st.pid, 10), 0);
    std::vector<FakeRobot::Command> after(robot.got.begin() + driving, robot.got.end());
    // A command already on its way may still come; then zeros, the first
    // within 200 ms (not at the 400 ms release), none after 1.3 s.
    const auto zero =
        std::find_if(after.begin(), after.end(), [](const auto& c) { return c.x == 0; });
    assert_true(zero != after.end());
    assert_true(zero->at - gone < std::chrono::milliseconds(200));
    for (auto c = zero; c != after.end(); ++c) {
        assert_int_equal(c->x, 0);
        assert_true(c->at - gone < std::chrono::milliseconds(1300));
    }
}

// The serial path: text lines on a pseudo-terminal, as a robot's serial
// telemetry arrives on a USB-serial adapter.
static void test_station_reads_a_serial_port(void**) {
    const char* suelo = getenv("SUELO_CMD");
    assert_non_null(suelo);
    int master = -1, slave = -1;
    char name[128];
    assert_int_equal(openpty(&master, &slave, name, nullptr, nullptr), 0);
    test::TempDir dir;
    const std::string log = dir.file("station.log");
    const pid_t station =
        spawn(std::string(suelo) + " station --listen 127.0.0.1:0 --http " +
                  "127.0.0.1:0 --serial " + name + " --record-tum " + dir.file("serial.tum") +
                  " --record-status " + dir.file("status.csv"),
              log);
    assert_true(!wait_for_line(log, "suelo station: http://", 10).empty());
    std::string lines;
    for (int i = 1; i <= 20; ++i) {
        char l[128];
        std::snprintf(l, sizeof l, "P %.3f %.4f 0.0000 0.0000 0.000 0.000 %.3f 80\n", i * 0.05,
                      i * 0.001, i * 0.5);
        lines += l;
    }
    lines += "S t=1.000 frames=90 cam=ok calib=done\n";
    assert_int_equal(write(master, lines.data(), lines.size()), static_cast<ssize_t>(lines.size()));
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    kill(station, SIGTERM);
    assert_int_equal(wait_exit(station, 10), 0);
    close(master);
    close(slave);
    const std::string tum = test::read_file(dir.file("serial.tum"));
    assert_int_equal(std::count(tum.begin(), tum.end(), '\n'), 20 + 2);  // and two comment lines
    assert_true(contains(tum, "\n1.000000 0.020000000 0.000000000 0.000000000 "));  // the 20th pose
    const std::string csv = test::read_file(dir.file("status.csv"));
    assert_true(contains(csv, "station_s,calib,cam,frames,t,line\n"));
    assert_true(contains(csv, ",done,ok,90,1.000,t=1.000 frames=90 cam=ok calib=done\n"));
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_station_against_the_simulator_in_chromium),
        cmocka_unit_test(test_station_reads_a_serial_port),
        cmocka_unit_test(test_station_serves_the_mosaic),
        cmocka_unit_test(test_station_refuses_a_foreign_origin),
        cmocka_unit_test(test_station_survives_malformed_drive_frames),
        cmocka_unit_test(test_station_stops_driving_when_the_page_disconnects),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
