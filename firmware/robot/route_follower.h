// Drives a route of waypoints on the firmware's own pose estimate, as the
// robot does on its own: the thesis's motions (turn in place towards the
// next waypoint, then drive straight to it), with a proportional heading
// correction while driving and a slow-down before each waypoint. Routes:
// the thesis's five circuits (Sec. 6.2), all closed and turning left, or
// any waypoint list.
#pragma once

#include <string>
#include <vector>

#include "drivers/differential_drive.h"
#include "fusion/planar_pose.h"

namespace suelo {

struct Waypoint {
    double x, y;  // metres, in the start frame (x forward, y left)
};

struct Route {
    std::string name;
    std::vector<Waypoint> points;  // the last one back at (0, 0) for a circuit
    double length() const;
};

// "rect" (20 x 12 cm), "trapezoid" (20/14 cm bases, 11 cm high), "square"
// (25 cm), "triangle" (25 x 25 x 35 cm), "triangle-30" (30 x 30 x 42 cm),
// or a file of "x y" lines in metres ('#' comments). Returns false with
// `error` set when the name is unknown or the file is bad.
bool load_route(const std::string& name_or_file, Route& route, std::string& error);
// The names of the built-in routes, for --help.
const char* builtin_routes();

struct FollowerParams {
    double speed_mps = 0.05;
    double turn_rate_rps = 0.785;      // 45 deg/s
    double heading_gain = 2.0;         // omega per rad of heading error while driving
    double turn_tolerance_rad = 0.02;  // start driving once aimed this well
    double reach_tolerance_m = 0.0005;
    double slow_down_m = 0.02;  // linear slow-down over the last 2 cm
    double min_speed_mps = 0.004;
    bool align_at_end = true;  // turn back to the start heading after the last waypoint
};

class RouteFollower {
  public:
    RouteFollower(const Route& route, const FollowerParams& p);
    // The command for the current pose estimate.
    drivers::DriveCommand update(const fusion::PoseSample& pose);
    bool done() const { return done_; }
    size_t next_index() const { return next_; }
    size_t size() const { return route_.points.size(); }

  private:
    enum class Phase { kTurn, kDrive, kAlign, kDone };
    Route route_;
    FollowerParams p_;
    size_t next_ = 0;
    Phase phase_ = Phase::kTurn;
    bool done_ = false;
};

}  // namespace suelo
