// Quaternion attitude (Mahony's nonlinear complementary filter on SO(3)):
// the gyro drives the quaternion; the accelerometer's gravity direction
// corrects roll and pitch; the magnetometer, when its reading is
// trustworthy, corrects yaw only (its error is projected on the vertical, so
// a disturbed field never tilts the attitude); an integral term estimates
// the gyro bias, and while the robot stands still the bias is pulled to the
// measured rate directly (zero-rate update).
//
// The magnetometer is ignored while disturbed: when the field's norm or
// inclination leaves the band around the reference taken at start (motors,
// steel in the floor).
// Pure computation; quaternions are (w, x, y, z), body to world.
#pragma once

#include <cstdint>

namespace suelo::fusion {

struct AhrsParams {
    double kp = 1.0;              // rad/s per unit of gravity error
    double ki = 0.1;              // bias integral gain
    double kp_mag = 0.3;          // yaw correction from the magnetometer
    double mag_norm_tol = 0.1;    // relative band around the reference norm
    double mag_incl_tol = 0.09;   // rad (5 deg) around the reference inclination
    double accel_norm_tol = 0.1;  // relative band around g for using the accelerometer
    double gyro_limit = 2000.0 * 3.14159265358979 / 180.0;  // sensor full scale, rad/s
};

class MahonyAhrs {
  public:
    explicit MahonyAhrs(const AhrsParams& p = AhrsParams{}) : p_(p) {}
    // Aligns roll and pitch with gravity; yaw = 0 (the world is the start
    // pose). The field seen now becomes the magnetometer's reference.
    void init(const double accel[3], const double* mag, const double gyro_bias[3]);
    // One step of dt seconds. accel and mag may be null.
    void update(double dt, const double gyro[3], const double* accel, const double* mag,
                bool still);
    bool initialized() const { return init_; }
    const double* q() const { return q_; }
    double roll() const;
    double pitch() const;
    double yaw() const;
    const double* bias() const { return bias_; }
    uint64_t mag_rejected() const { return mag_rejected_; }
    uint64_t mag_used() const { return mag_used_; }
    uint64_t saturated() const { return saturated_; }

  private:
    // The feedback terms, added to e: gravity's (roll, pitch) and the
    // magnetometer's (yaw, while the field looks undisturbed).
    void add_gravity_error(const double a[3], double e[3]) const;
    void add_mag_error(const double m[3], double e[3]);
    void integrate(double dt, const double w[3]);
    void rotate_to_world(const double v[3], double out[3]) const;
    void rotate_to_body(const double v[3], double out[3]) const;

    AhrsParams p_;
    bool init_ = false;
    double q_[4] = {1, 0, 0, 0};
    double bias_[3] = {0, 0, 0};
    double mag_ref_norm_ = 0, mag_ref_incl_ = 0;
    double mag_ref_heading_ = 0;  // direction of the horizontal field in the world frame
    bool have_mag_ref_ = false;
    uint64_t mag_rejected_ = 0, mag_used_ = 0, saturated_ = 0;
};

}  // namespace suelo::fusion
