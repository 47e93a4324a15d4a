#include "fusion/mount_calibration.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace suelo::fusion {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr int kRateHalf = 5;           // frames each side of a frame's turn rate and speed
constexpr double kOverlapFrames = 10;  // frames a rate window spans: residuals correlated

double wrap(double a) {
    return std::remainder(a, 2 * M_PI);
}

// The track with its yaw unwrapped, and each frame's turn rate and speed
// over +-kRateHalf frames.
struct Motion {
    std::vector<TrackPoint> p;
    std::vector<double> rate, speed;
};

Motion motion_of(const std::vector<TrackPoint>& track) {
    Motion m;
    m.p = track;
    for (size_t i = 1; i < m.p.size(); ++i)
        m.p[i].yaw = m.p[i - 1].yaw + wrap(track[i].yaw - track[i - 1].yaw);
    const int n = static_cast<int>(m.p.size());
    m.rate.assign(n, 0.0);
    m.speed.assign(n, 0.0);
    for (int i = 0; i < n; ++i) {
        const int a = std::max(0, i - kRateHalf), b = std::min(n - 1, i + kRateHalf);
        const double dt = m.p[b].t - m.p[a].t;
        if (dt <= 0) continue;
        m.rate[i] = (m.p[b].yaw - m.p[a].yaw) / dt;
        m.speed[i] = std::hypot(m.p[b].x - m.p[a].x, m.p[b].y - m.p[a].y) / dt;
    }
    return m;
}

// One straight leg: its body-frame displacement summed frame by frame (the
// heading's jitter cancels; the chassis's rocking, which moves the view
// sideways, only at the leg's ends).
struct Leg {
    double fx = 0, fy = 0;  // forward and left, summed
    int frames = 0;
};

bool straight(const Motion& m, const MountCalibrationParams& p, size_t i) {
    return std::fabs(m.rate[i]) <= p.straight_rate_dps * kDeg && m.speed[i] >= p.min_speed_mps;
}

std::vector<Leg> straight_legs_of(const Motion& m, const MountCalibrationParams& p) {
    std::vector<Leg> legs;
    for (size_t i = 0; i + 1 < m.p.size(); ++i) {
        if (!straight(m, p, i) || !straight(m, p, i + 1)) continue;
        if (i == 0 || !straight(m, p, i - 1) || legs.empty()) legs.emplace_back();
        const double h = 0.5 * (m.p[i].yaw + m.p[i + 1].yaw), c = std::cos(h), s = std::sin(h);
        const double dx = m.p[i + 1].x - m.p[i].x, dy = m.p[i + 1].y - m.p[i].y;
        Leg& l = legs.back();
        l.fx += c * dx + s * dy;
        l.fy += -s * dx + c * dy;
        ++l.frames;
    }
    return legs;
}

// Straight driving: the direction the floor moves in against the heading,
// per leg (modulo a half turn: reversing is straight driving too),
// weighted by the legs' lengths; the error from the legs' scatter.
bool estimate_yaw(const Motion& m, const MountCalibrationParams& p, MountCalibration& out,
                  std::string& why) {
    double sw = 0, s = 0, s2 = 0;
    int n = 0;
    for (const Leg& l : straight_legs_of(m, p)) {
        const double len = std::hypot(l.fx, l.fy);
        if (len < 0.02) continue;
        double a = std::atan2(l.fy, l.fx);
        if (a > M_PI / 2) a -= M_PI;
        if (a < -M_PI / 2) a += M_PI;
        sw += len;
        s += len * a;
        s2 += len * a * a;
        ++n;
    }
    out.straight_driven_m = sw;
    if (sw < p.min_straight_m || n < 1) {
        char b[200];
        std::snprintf(b, sizeof b,
                      "no straight segment: %.3f m driven straight (%.2f m needed); drive "
                      "straight ahead at least %.0f cm without turning",
                      sw, p.min_straight_m, 100 * p.min_straight_m * 1.5);
        why = b;
        return false;
    }
    const double mean = s / sw, var = std::max(0.0, s2 / sw - mean * mean);
    out.yaw_deg.value = -mean / kDeg;
    // One leg has no scatter: its length's resolution of a 0.3 mm sideways rock.
    out.yaw_deg.sd = (n > 1 ? std::sqrt(var / (n - 1)) : 3e-4 / sw) / kDeg;
    out.yaw_legs = n;
    return true;
}

struct Turn {
    size_t first = 0, last = 0;
};

std::vector<Turn> turns_in_place(const Motion& m, const MountCalibrationParams& p) {
    std::vector<Turn> turns;
    bool in = false;
    size_t quiet = 0;
    for (size_t i = 0; i < m.p.size(); ++i) {
        const bool turning = std::fabs(m.rate[i]) > p.turn_rate_dps * kDeg;
        if (turning && !in) turns.push_back({i, i});
        if (turning) {
            turns.back().last = i;
            quiet = 0;
        }
        in = turning || (in && ++quiet <= 3);
    }
    turns.erase(std::remove_if(turns.begin(), turns.end(),
                               [](const Turn& t) { return t.last < t.first + 10; }),
                turns.end());
    return turns;
}

// p - mean(p) = (R(yaw) - mean(R(yaw))) u over each turn: normal equations.
struct OffsetFit {
    double ata[3] = {0, 0, 0}, atb[2] = {0, 0}, btb = 0;
    int rows = 0;
    void add_turn(const Motion& m, const Turn& t);
};

void OffsetFit::add_turn(const Motion& m, const Turn& t) {
    double mx = 0, my = 0, mc = 0, ms = 0;
    const double n = static_cast<double>(t.last - t.first + 1);
    for (size_t i = t.first; i <= t.last; ++i) {
        mx += m.p[i].x / n;
        my += m.p[i].y / n;
        mc += std::cos(m.p[i].yaw) / n;
        ms += std::sin(m.p[i].yaw) / n;
    }
    for (size_t i = t.first; i <= t.last; ++i) {
        const double c = std::cos(m.p[i].yaw) - mc, s = std::sin(m.p[i].yaw) - ms;
        const double bx = m.p[i].x - mx, by = m.p[i].y - my;
        // rows (c, -s) . u = bx and (s, c) . u = by
        ata[0] += c * c + s * s;
        ata[2] += c * c + s * s;
        atb[0] += c * bx + s * by;
        atb[1] += -s * bx + c * by;
        btb += bx * bx + by * by;
        rows += 2;
    }
}

bool estimate_offset(const Motion& m, const MountCalibrationParams& p, MountCalibration& out,
                     double u[2], std::string& why) {
    const std::vector<Turn> turns = turns_in_place(m, p);
    OffsetFit fit;
    double turned = 0;
    for (const Turn& t : turns) {
        fit.add_turn(m, t);
        turned += std::fabs(m.p[t.last].yaw - m.p[t.first].yaw) / kDeg;
    }
    out.turned_deg = turned;
    out.turns = static_cast<int>(turns.size());
    if (turned < p.min_turn_deg || fit.ata[0] <= 0) {
        char b[240];
        std::snprintf(b, sizeof b,
                      "too little rotation: %.0f deg turned in place (%.0f needed); turn in "
                      "place at least a full turn in all (e.g. four quarter turns), above %.0f "
                      "deg/s",
                      turned, p.min_turn_deg, 2 * p.turn_rate_dps);
        why = b;
        return false;
    }
    u[0] = fit.atb[0] / fit.ata[0];  // A'A is diagonal: (c, -s) and (s, c) are orthogonal
    u[1] = fit.atb[1] / fit.ata[2];
    const double sse = std::max(0.0, fit.btb - u[0] * fit.atb[0] - u[1] * fit.atb[1]);
    const double var = sse / std::max(1, fit.rows - 2);
    out.turn_residual_m = std::sqrt(var);
    out.offset_x_m.sd = std::sqrt(var / fit.ata[0] * kOverlapFrames);
    out.offset_y_m.sd = std::sqrt(var / fit.ata[2] * kOverlapFrames);
    if (out.turn_residual_m > p.max_turn_residual_m) {
        char b[240];
        std::snprintf(b, sizeof b,
                      "the turns are not in place (the camera's path is %.1f mm RMS off a "
                      "circle): turn on the spot, both wheels opposite, without driving",
                      1e3 * out.turn_residual_m);
        why = b;
        return false;
    }
    return true;
}

}  // namespace

namespace {

// The gyro's yaw integrated at its sample times, read at any time (linear).
class GyroAngle {
  public:
    explicit GyroAngle(const std::vector<GyroPoint>& g) : t_(g.size()), a_(g.size(), 0.0) {
        for (size_t i = 0; i < g.size(); ++i) {
            t_[i] = g[i].t;
            if (i > 0) a_[i] = a_[i - 1] + 0.5 * (g[i].wz + g[i - 1].wz) * (g[i].t - g[i - 1].t);
        }
    }
    bool covers(double t) const { return !t_.empty() && t >= t_.front() && t <= t_.back(); }
    double at(double t) const {
        const size_t k = std::upper_bound(t_.begin(), t_.end(), t) - t_.begin();
        if (k == 0) return a_.front();
        if (k >= t_.size()) return a_.back();
        const double f = (t - t_[k - 1]) / (t_[k] - t_[k - 1]);
        return a_[k - 1] + f * (a_[k] - a_[k - 1]);
    }

  private:
    std::vector<double> t_, a_;
};

// vision dyaw = k gyro dyaw(shifted by tau) + b dt over frame pairs.
struct ShiftFit {
    double sse = 0, k = 0, var_k = 0, var = 0;
    int n = 0;
};

ShiftFit fit_shift(const Motion& m, const GyroAngle& g, double tau, int h) {
    double sxx = 0, sxd = 0, sdd = 0, sxy = 0, sdy = 0, syy = 0;
    ShiftFit f;
    for (size_t i = h; i + h < m.p.size(); ++i) {
        const double t0 = m.p[i - h].t + tau, t1 = m.p[i + h].t + tau;
        if (!g.covers(t0) || !g.covers(t1)) continue;
        const double x = g.at(t1) - g.at(t0), d = t1 - t0, y = m.p[i + h].yaw - m.p[i - h].yaw;
        sxx += x * x;
        sxd += x * d;
        sdd += d * d;
        sxy += x * y;
        sdy += d * y;
        syy += y * y;
        ++f.n;
    }
    const double det = sxx * sdd - sxd * sxd;
    if (f.n < 10 || det <= 0) return f;
    f.k = (sxy * sdd - sdy * sxd) / det;
    const double b = (sdy * sxx - sxy * sxd) / det;
    f.sse = std::max(0.0, syy - f.k * sxy - b * sdy);
    f.var = f.sse / (f.n - 3);
    f.var_k = f.var * sdd / det;
    return f;
}

// Scanned at 1 ms, refined at 0.1 ms around the best, then a parabola.
bool estimate_timing(const Motion& m, const std::vector<GyroPoint>& gyro,
                     const MountCalibrationParams& p, MountCalibration& out, std::string& why) {
    const GyroAngle g(gyro);
    const int h = p.window_frames;
    double best = 0, best_sse = INFINITY;
    for (double tau = -p.max_offset_ms; tau <= p.max_offset_ms; tau += 1.0) {
        const ShiftFit f = fit_shift(m, g, 1e-3 * tau, h);
        if (f.n >= 10 && f.sse < best_sse) best_sse = f.sse, best = tau;
    }
    if (!std::isfinite(best_sse)) {
        why = "the gyro does not cover the frames: record the IMU with the camera";
        return false;
    }
    const double step = 0.1;
    double fine = best;
    for (double tau = best - 1.5; tau <= best + 1.5; tau += step) {
        const ShiftFit f = fit_shift(m, g, 1e-3 * tau, h);
        if (f.n >= 10 && f.sse < best_sse) best_sse = f.sse, fine = tau;
    }
    const double sm = fit_shift(m, g, 1e-3 * (fine - step), h).sse;
    const double sp = fit_shift(m, g, 1e-3 * (fine + step), h).sse;
    const double curv = (sm + sp - 2 * best_sse) / (step * step);  // d2 SSE / d tau2, per ms^2
    const double off = curv > 0 ? 0.5 * (sm - sp) / (curv * step * step) * step : 0.0;
    const double tau = fine + std::clamp(off, -step, step);
    const ShiftFit f = fit_shift(m, g, 1e-3 * tau, h);
    out.time_offset_ms.value = tau;
    out.time_offset_ms.sd = curv > 0 ? std::sqrt(2 * f.var / curv * 2 * h) : INFINITY;
    out.gyro_scale.value = 1.0 / f.k - 1.0;
    out.gyro_scale.sd = std::sqrt(f.var_k * 2 * h) / (f.k * f.k);
    return true;
}

// The legs between turns: each one's chord, the lever arm taken out.
double straight_legs(const Motion& m, const MountCalibrationParams& p, const double u[2]) {
    const std::vector<Turn> turns = turns_in_place(m, p);
    auto body = [&](size_t i, double& x, double& y) {
        const double c = std::cos(m.p[i].yaw), s = std::sin(m.p[i].yaw);
        x = m.p[i].x - (c * u[0] - s * u[1]);
        y = m.p[i].y - (s * u[0] + c * u[1]);
    };
    double sum = 0;
    size_t from = 0;
    for (size_t k = 0; k <= turns.size(); ++k) {
        const size_t to = k < turns.size() ? turns[k].first : m.p.size() - 1;
        double x0, y0, x1, y1;
        body(from, x0, y0);
        body(to, x1, y1);
        const double chord = std::hypot(x1 - x0, y1 - y0);
        if (chord > 0.01) sum += chord;
        if (k < turns.size()) from = turns[k].last;
    }
    return sum;
}

}  // namespace

bool calibrate_mount(const std::vector<TrackPoint>& track, const std::vector<GyroPoint>& gyro,
                     const MountCalibrationParams& p, MountCalibration& out, std::string& why) {
    out = MountCalibration{};
    out.duration_s = track.size() > 1 ? track.back().t - track.front().t : 0.0;
    if (track.size() < 50 || out.duration_s < p.min_duration_s) {
        char b[200];
        std::snprintf(b, sizeof b,
                      "recording too short: %.1f s, %zu frames (%.0f s needed); record the whole "
                      "procedure: rest, straight legs, turns in place",
                      out.duration_s, track.size(), p.min_duration_s);
        why = b;
        return false;
    }
    if (gyro.size() < 10) {
        why = "no gyro samples: record with the IMU (mav0/imu0/data.csv)";
        return false;
    }
    const Motion m = motion_of(track);
    double u[2] = {0, 0};
    if (!estimate_yaw(m, p, out, why) || !estimate_offset(m, p, out, u, why) ||
        !estimate_timing(m, gyro, p, out, why))
        return false;
    // u is in the frame the current model assumes; the body's is turned by the yaw found.
    const double a = out.yaw_deg.value * kDeg, c = std::cos(a), s = std::sin(a);
    out.offset_x_m.value = c * u[0] - s * u[1];
    out.offset_y_m.value = s * u[0] + c * u[1];
    out.straight_m = straight_legs(m, p, u);
    return true;
}

}  // namespace suelo::fusion
