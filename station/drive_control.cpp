#include "station/drive_control.h"

#include <algorithm>

namespace suelo::station {

bool DriveControl::is_page(Session s) const {
    return s != 0 && std::find(pages_.begin(), pages_.end(), s) != pages_.end();
}

void DriveControl::opened(Session s) {
    if (s != 0 && !is_page(s)) pages_.push_back(s);
}

void DriveControl::closed(Session s, TimeNs t) {
    const auto it = std::find(pages_.begin(), pages_.end(), s);
    if (it == pages_.end()) return;
    pages_.erase(it);
    // The hand on the controls is gone: nobody is left to release them.
    // A page that never drove leaves nothing to stop (and sends nothing).
    const bool active = moving() || t < zero_until_;
    if ((s == driver_ || pages_.empty()) && active) stop(t);
}

void DriveControl::stop(TimeNs t) {
    x_ = r_ = 0;
    driver_ = 0;
    updated_ = t;
    zero_until_ = t + kZeroFor;
    send_now_ = true;
}

bool DriveControl::command(Session s, const PageCommand& c, TimeNs t) {
    if (!is_page(s)) return false;
    if (c.kind == PageCommand::Kind::kStop) {
        stop(t);
        return true;
    }
    x_ = manual_control_axis(c.x);
    r_ = manual_control_axis(c.r);
    driver_ = s;
    updated_ = t;
    if (!moving()) zero_until_ = t + kZeroFor;
    return true;
}

bool DriveControl::due(TimeNs t, int16_t& x, int16_t& r) {
    if (moving() && t - updated_ > kReleaseAfter) stop(t);
    const bool active = moving() || t < zero_until_;
    if (!active || (!send_now_ && t - last_sent_ < kPeriod)) return false;
    send_now_ = false;
    last_sent_ = t;
    x = x_;
    r = r_;
    return true;
}

}  // namespace suelo::station
