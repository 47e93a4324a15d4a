// What the station's page may say over its WebSocket, read from untrusted
// text: any page a browser shows could open the socket, and the frame is
// whatever it sent. A frame is a JSON object, one of
//   {"type":"drive","x":X,"r":R}   hold this motion (refreshed every 100 ms)
//   {"type":"stop"}                stop now
// X (forward speed) and R (turn rate, clockwise positive) are fractions of
// the robot's maximum, finite numbers in [-1, 1]. Anything else, another
// key included, is refused whole: a frame is never half applied.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace suelo::station {

struct PageCommand {
    enum class Kind { kDrive, kStop };
    Kind kind = Kind::kStop;
    double x = 0, r = 0;  // kDrive: -1..1
};

// The longest frame read: the page's are under 60 bytes.
constexpr size_t kMaxPageMessageBytes = 1024;

// False with the reason in `error` (the frame is to be dropped). Never throws.
bool parse_page_message(const char* data, size_t len, PageCommand& out, std::string& error);

// MANUAL_CONTROL's -1000..1000 for a fraction in [-1, 1].
int16_t manual_control_axis(double fraction);

}  // namespace suelo::station
