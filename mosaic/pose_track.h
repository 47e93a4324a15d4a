// A trajectory as timed SE(2) poses, and the pose at any time between two
// of them (a frame's time in another stream's samples: ground truth at
// 200 Hz, suelo's poses at the frames). Pure and header-only.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "mosaic/floor_mosaic.h"

namespace suelo::mosaic {

struct StampedPose {
    int64_t t_ns = 0;
    RobotPose pose;
};

// Linear in x, y, roll, pitch and (the short way round) in yaw between the samples
// around t, which must be sorted by time. False when t lies outside the
// samples, or between two more than max_gap_ns apart: nothing to say there.
inline bool pose_at(const std::vector<StampedPose>& track, int64_t t_ns, int64_t max_gap_ns,
                    RobotPose& out) {
    auto later = std::lower_bound(track.begin(), track.end(), t_ns,
                                  [](const StampedPose& p, int64_t t) { return p.t_ns < t; });
    if (later == track.end()) return false;
    if (later->t_ns == t_ns) {
        out = later->pose;
        return true;
    }
    if (later == track.begin()) return false;
    const StampedPose& a = *(later - 1);
    const StampedPose& b = *later;
    if (b.t_ns - a.t_ns > max_gap_ns) return false;
    const double f = static_cast<double>(t_ns - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
    out.x = a.pose.x + f * (b.pose.x - a.pose.x);
    out.y = a.pose.y + f * (b.pose.y - a.pose.y);
    out.yaw = a.pose.yaw + f * std::remainder(b.pose.yaw - a.pose.yaw, 2 * M_PI);
    out.roll = a.pose.roll + f * (b.pose.roll - a.pose.roll);
    out.pitch = a.pose.pitch + f * (b.pose.pitch - a.pose.pitch);
    return true;
}

// The rigid motion that takes pose `from` onto pose `to`, applied to p:
// another trajectory's pose drawn in this one's frame (both at one time).
inline RobotPose carry(const RobotPose& from, const RobotPose& to, const RobotPose& p) {
    const double dyaw = to.yaw - from.yaw, c = std::cos(dyaw), s = std::sin(dyaw);
    const double dx = p.x - from.x, dy = p.y - from.y;
    return RobotPose{to.x + c * dx - s * dy, to.y + s * dx + c * dy, p.yaw + dyaw, p.roll, p.pitch};
}

}  // namespace suelo::mosaic
