// The reference thesis's attitude chain (Sec. 5.3, Fig. 5.6), kept as a
// selectable mode to compare against:
//   accelerometer -> low-pass PB1 -> roll, pitch from gravity
//   magnetometer  -> hard-iron offset -> low-pass PB2 -> tilt-compensated heading
//   gyroscope     -> low-pass PB3 -> trapezoid integration on the 100 ms tick
//   complementary filter FC: angle = FC (angle + gyro increment) + (1 - FC) measured
// Low-pass filters are y = alpha y + (1 - alpha) x (Eq. 5.42 as intended; the
// printed form is garbled), the complementary filter is Eq. 5.44, the
// integration Eqs. 5.38-5.40; tilt uses the standard formulas (Eq. 5.28 is
// garbled in print). Angles are relative to the attitude at the first tick.
// FC weighs the gyro path, as the thesis's prose describes (gyro short term,
// accelerometer and magnetometer long term); Eq. 5.44 as printed puts alpha
// on its "sensor 1". The gyro bias comes from the first N samples (Eq. 5.22).
// Pure computation.
#pragma once

#include "base/imu_sample.h"
#include "base/time.h"

namespace suelo::fusion {

struct ThesisParams {
    double pb1 = 0.9;                  // accelerometer low-pass (Table 5.1)
    double pb2 = 0.9;                  // magnetometer low-pass (Table 5.1)
    double pb3 = 0.6;                  // gyroscope low-pass (Table 5.1)
    double fc = 0.8;                   // complementary filter (Table 5.1)
    double mag_offset[3] = {0, 0, 0};  // hard iron, gauss
    double gyro_bias[3] = {0, 0, 0};   // rad/s, from calibration at rest
};

struct Attitude {
    TimeNs t = 0;
    double roll = 0, pitch = 0, yaw = 0;  // rad
};

class ThesisAttitude {
  public:
    ThesisAttitude(const ThesisParams& p, int calibration_samples)
        : p_(p), calib_n_(calibration_samples) {}
    void add_imu(const ImuSample& s);
    void add_mag(const MagSample& m);
    // The integrator tick (every 100 ms on the scheduler).
    void tick(TimeNs t);
    const Attitude& attitude() const { return att_; }
    bool started() const { return started_; }

  private:
    void measured(double& roll, double& pitch, double& yaw) const;

    ThesisParams p_;
    int calib_n_;
    int calib_seen_ = 0;
    double calib_sum_[3] = {0, 0, 0};
    double acc_[3] = {0, 0, 9.80665};
    double mag_[3] = {1, 0, 0};
    double rate_[3] = {0, 0, 0};
    double last_rate_[3] = {0, 0, 0};
    bool have_acc_ = false, have_mag_ = false, have_rate_ = false;
    bool started_ = false;
    double yaw0_ = 0, roll0_ = 0, pitch0_ = 0;
    TimeNs last_tick_ = 0;
    Attitude att_;
};

}  // namespace suelo::fusion
