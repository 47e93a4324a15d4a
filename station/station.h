// `suelo station` (host build): watch the robot live and drive it from a
// laptop. It receives the pose stream (UDP, and optionally a serial port;
// MAVLink 2 or text lines, as firmware/telemetry.h sends them), serves a
// self-contained web page (libwebsockets: HTTP for the page, a WebSocket for
// the live data and the drive controls; 127.0.0.1 by default), sends the
// page's drive controls to the robot as signed MANUAL_CONTROL (the robot's
// command link), and records what arrives to a TUM file and a CSV of status
// messages.
#pragma once

#include <string>
#include <vector>

namespace suelo::station {

struct StationOptions {
    std::string listen = "0.0.0.0:14550";  // telemetry in
    std::string http = "127.0.0.1:8080";   // the page (port 0: any free port)
    std::string
        robot;  // ip:port for commands ("": learned from its MAVLink stream, robot_address.h)
    std::string serial;  // also read the stream from this port
    int baud = 115200;
    std::string key_file;  // MAVLink signing key: without it the page cannot drive
    int target_system = 1;
    std::string record_tum, record_status;
    std::string mosaic;  // a floor mosaic PNG (suelo mosaic) the page draws under the trajectory
    // Origins (http://host[:port]) besides the station's own whose pages may
    // open the drive WebSocket (station/origin_policy.h).
    std::vector<std::string> allow_origins;
    double duration_s = 0;   // 0: until SIGINT/SIGTERM
    double silence_s = 1.5;  // no telemetry this long: "the robot stopped answering"
};

// Returns the exit code; failures explained on stderr. Prints the page's
// URL on stdout once it is serving.
int run_station(const StationOptions& opt);

}  // namespace suelo::station
