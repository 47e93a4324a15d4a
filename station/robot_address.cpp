#include "station/robot_address.h"

namespace suelo::station {

void RobotAddress::fix(const hal::Endpoint& robot) {
    robot_ = robot;
    known_ = fixed_ = true;
}

bool RobotAddress::datagram(const hal::Endpoint& from, const uint8_t* data, size_t len) {
    if (fixed_) return true;
    if (known_) {
        if (from == robot_) return true;
        ++foreign_;
        return false;
    }
    if (from_robot(data, len)) {
        robot_ = from;
        known_ = true;
    }
    return true;  // before the robot is known, every stream is shown
}

bool RobotAddress::from_robot(const uint8_t* data, size_t len) {
    bool robot = false;
    parser_.datagram(data, len, [&](const mavlink::Frame& f) {
        robot |= f.sysid == sysid_ && f.compid == mavlink::kCompVisualInertialOdometry &&
                 (f.msgid == mavlink::kMsgHeartbeat || f.msgid == mavlink::kMsgOdometry);
    });
    return robot;
}

}  // namespace suelo::station
