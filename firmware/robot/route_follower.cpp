#include "firmware/robot/route_follower.h"

#include "base/input_file.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace suelo {
namespace {

double wrap(double a) {
    return std::remainder(a, 2 * M_PI);
}

// A closed circuit: alternating straight sides and left turns, starting at
// the origin heading +x (make_dataset.py's circuit_segments).
Route polygon(const std::string& name, const std::vector<double>& sides,
              const std::vector<double>& turns) {
    Route r;
    r.name = name;
    double x = 0, y = 0, h = 0;
    for (size_t i = 0; i < sides.size(); ++i) {
        x += sides[i] * std::cos(h);
        y += sides[i] * std::sin(h);
        if (i + 1 == sides.size()) x = y = 0;  // closes exactly
        r.points.push_back(Waypoint{x, y});
        h += turns[i];
    }
    return r;
}

}  // namespace

double Route::length() const {
    double len = 0, x = 0, y = 0;
    for (const auto& p : points) {
        len += std::hypot(p.x - x, p.y - y);
        x = p.x;
        y = p.y;
    }
    return len;
}

const char* builtin_routes() {
    return "rect, trapezoid, square, triangle, triangle-30";
}

bool load_route(const std::string& name, Route& route, std::string& error) {
    const double q = M_PI / 2;
    if (name == "rect") {
        route = polygon(name, {0.20, 0.12, 0.20, 0.12}, {q, q, q, q});
    } else if (name == "square") {
        route = polygon(name, {0.25, 0.25, 0.25, 0.25}, {q, q, q, q});
    } else if (name == "triangle" || name == "triangle-30") {
        const double a = name == "triangle" ? 0.25 : 0.30, b = a, c = std::hypot(a, b);
        route = polygon(name, {a, b, c}, {q, M_PI - std::atan2(a, b), M_PI - std::atan2(b, a)});
    } else if (name == "trapezoid") {
        const double a = 0.20, b = 0.14, h = 0.11;
        const double leg = std::hypot((a - b) / 2, h), base = std::atan2(h, (a - b) / 2);
        route = polygon(name, {a, leg, b, leg}, {M_PI - base, base, base, M_PI - base});
    } else {
        InputFile in;
        if (!in.open(name, InputKind::kRoute)) {
            error = in.refusal() == InputFile::Refusal::kCannotOpen
                        ? "'" + name + "' is neither a built-in route (" + builtin_routes() +
                              ") nor a readable waypoint file"
                        : in.error();
            return false;
        }
        route = Route{};
        route.name = name;
        std::string line;
        int lineno = 0;
        while (in.next_line(line)) {
            ++lineno;
            const size_t hash = line.find('#');
            if (hash != std::string::npos) line.resize(hash);
            std::istringstream ss(line);
            double x, y;
            std::string rest;
            if (!(ss >> x)) {
                if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
                error = name + ":" + std::to_string(lineno) + ": expected 'x y' in metres";
                return false;
            }
            if (!(ss >> y) || (ss >> rest) || !std::isfinite(x) || !std::isfinite(y) ||
                std::fabs(x) > 100 || std::fabs(y) > 100) {
                error = name + ":" + std::to_string(lineno) + ": expected 'x y' in metres";
                return false;
            }
            route.points.push_back(Waypoint{x, y});
        }
        if (!in.error().empty()) return error = in.error(), false;
        if (route.points.empty()) {
            error = name + ": no waypoints";
            return false;
        }
    }
    return true;
}

RouteFollower::RouteFollower(const Route& route, const FollowerParams& p) : route_(route), p_(p) {
    if (route_.points.empty()) done_ = true;
}

drivers::DriveCommand RouteFollower::update(const fusion::PoseSample& pose) {
    drivers::DriveCommand cmd;
    if (done_) return cmd;
    auto turn_towards = [&](double heading) {
        const double err = wrap(heading - pose.yaw);
        if (std::fabs(err) < p_.turn_tolerance_rad) return true;
        // Slower near the aim so the ramp does not overshoot.
        cmd.omega = std::copysign(std::min(p_.turn_rate_rps, 3.0 * std::fabs(err) + 0.05), err);
        return false;
    };
    if (phase_ == Phase::kAlign) {
        if (turn_towards(0.0)) {
            phase_ = Phase::kDone;
            done_ = true;
        }
        return cmd;
    }
    // The current side: from the previous waypoint (the start for the
    // first) to the next one.
    const Waypoint a = next_ == 0 ? Waypoint{0, 0} : route_.points[next_ - 1];
    const Waypoint& b = route_.points[next_];
    const double len = std::hypot(b.x - a.x, b.y - a.y);
    const double ux = len > 1e-9 ? (b.x - a.x) / len : std::cos(pose.yaw);
    const double uy = len > 1e-9 ? (b.y - a.y) / len : std::sin(pose.yaw);
    const double along = (pose.x - a.x) * ux + (pose.y - a.y) * uy;
    const double cross = -(pose.x - a.x) * uy + (pose.y - a.y) * ux;  // left of the side: > 0
    const double remaining = len - along;
    if (remaining < p_.reach_tolerance_m) {
        ++next_;
        phase_ = Phase::kTurn;
        if (next_ == route_.points.size()) phase_ = p_.align_at_end ? Phase::kAlign : Phase::kDone;
        done_ = phase_ == Phase::kDone;
        return cmd;  // stop for one cycle between the motions
    }
    const double side = std::atan2(uy, ux);
    if (phase_ == Phase::kTurn) {
        if (!turn_towards(side)) return cmd;
        phase_ = Phase::kDrive;
    }
    // Driving along the side: steer back onto it (look-ahead 1 cm, or twice
    // the distance off it: the correction stays under 27 deg, so that being
    // off the side never sends the robot back to turn in place, where it is
    // already aimed along the side, for ever), slower over the last
    // slow_down_m.
    const double target = side - std::atan2(cross, std::max(0.01, 2.0 * std::fabs(cross)));
    const double err = wrap(target - pose.yaw);
    if (std::fabs(err) > 0.5) {  // far off: turn in place again
        phase_ = Phase::kTurn;
        return cmd;
    }
    cmd.v = std::max(p_.min_speed_mps, p_.speed_mps * std::min(1.0, remaining / p_.slow_down_m));
    cmd.omega = std::clamp(p_.heading_gain * err, -p_.turn_rate_rps, p_.turn_rate_rps);
    return cmd;
}

}  // namespace suelo
