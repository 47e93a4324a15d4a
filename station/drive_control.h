// When the station sends MANUAL_CONTROL, and what: a pure state machine
// over the pages connected (sessions that passed the origin check), the
// commands they send and the time, so that the rules below are tested
// without a socket.
//  - Only an open page drives: a command from any other session is dropped.
//  - A held motion is refreshed by the page every 100 ms; 400 ms without
//    one is a release (a page that froze or lost its network).
//  - A stop, a release, and the driving page (or the last page) going
//    away send zeros for one second, at once, then nothing: the robot's
//    deadman holds it, and no more commands go out until a page drives.
//  - Commands go out at 10 Hz while there is something to send.
#pragma once

#include <cstdint>
#include <vector>

#include "base/time.h"
#include "station/page_message.h"

namespace suelo::station {

class DriveControl {
  public:
    using Session = uint64_t;  // 0 is never a page

    void opened(Session s);
    void closed(Session s, TimeNs t);
    // False (dropped) when `s` is not an open page.
    bool command(Session s, const PageCommand& c, TimeNs t);
    // True when a MANUAL_CONTROL is due at `t`, with its axes (-1000..1000).
    bool due(TimeNs t, int16_t& x, int16_t& r);

    size_t pages() const { return pages_.size(); }
    bool moving() const { return x_ != 0 || r_ != 0; }

  private:
    bool is_page(Session s) const;
    void stop(TimeNs t);

    static constexpr TimeNs kPeriod = 100 * kNsPerMs;
    static constexpr TimeNs kReleaseAfter = 400 * kNsPerMs;
    static constexpr TimeNs kZeroFor = kNsPerSec;

    std::vector<Session> pages_;
    Session driver_ = 0;  // the page whose command is held
    int16_t x_ = 0, r_ = 0;
    TimeNs updated_ = 0, zero_until_ = 0;
    TimeNs last_sent_ = 0;
    bool send_now_ = false;
};

}  // namespace suelo::station
