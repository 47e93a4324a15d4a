// Magnetometer hard-iron offset from a calibration turn: the field measured
// while the robot turns in place traces a circle (a sphere for a full 3-D
// tumble) around the offset; the offset is the centre of the per-axis
// extremes. Refused when the turn did not cover enough headings. Pure.
#pragma once

#include <string>

namespace suelo::fusion {

class MagCalibration {
  public:
    void add(const double field[3]);
    // True with the offset when the samples span a full turn (x and y each
    // swept over at least `min_span` gauss); else `why` says what is missing.
    // z stays 0 unless the samples also sweep z (a 3-D tumble).
    bool solve(double offset[3], std::string& why, double min_span = 0.2) const;
    int samples() const { return n_; }

  private:
    double lo_[3] = {1e9, 1e9, 1e9}, hi_[3] = {-1e9, -1e9, -1e9};
    int n_ = 0;
};

}  // namespace suelo::fusion
