// Where the station sends its drive commands. With --robot, there. Without
// it, the address is learned from the robot's stream, but only from a
// datagram holding a MAVLink 2 HEARTBEAT or ODOMETRY frame that passes its
// length and CRC checks and comes from the robot's system id and
// MAV_COMP_ID_VISUAL_INERTIAL_ODOMETRY (197), and then kept for the
// session: datagrams from any other sender are counted and not read.
//
// Why not "whoever sent the last datagram": a 1-byte spoof at 500/s then
// captured the signed commands (and the robot, missing them, stopped on its
// deadman). The robot's stream is not signed, so a CRC-valid frame proves
// only that the sender speaks MAVLink, not that it is the robot: a spoofer
// who is first, before the robot's first frame, still wins, which is why
// the page shows the address and --robot is the way to be sure. Keeping the
// first address means a robot that moves to another address needs a
// station restart (its udp_bind port is fixed, so a robot restart does not).
#pragma once

#include <cstddef>
#include <cstdint>

#include "hal/datagram.h"
#include "protocol/mavlink.h"

namespace suelo::station {

class RobotAddress {
  public:
    explicit RobotAddress(uint8_t robot_sysid) : sysid_(robot_sysid) {}
    // --robot: fixed, nothing learned, every datagram read.
    void fix(const hal::Endpoint& robot);
    // A datagram from `from`: true when it is to be read as telemetry.
    bool datagram(const hal::Endpoint& from, const uint8_t* data, size_t len);
    bool known() const { return known_; }
    bool fixed() const { return fixed_; }
    const hal::Endpoint& endpoint() const { return robot_; }
    uint64_t foreign() const { return foreign_; }  // datagrams from others, dropped

  private:
    bool from_robot(const uint8_t* data, size_t len);

    uint8_t sysid_;
    hal::Endpoint robot_{};
    bool known_ = false, fixed_ = false;
    uint64_t foreign_ = 0;
    mavlink::Parser parser_;  // unsigned: the robot's stream is not signed
};

}  // namespace suelo::station
