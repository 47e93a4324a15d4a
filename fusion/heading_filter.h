// Heading from the gyro and vision's rotation from its keyframe: a Kalman
// filter over x = (yaw, gyro bias, yaw at the keyframe).
//
// Vision measures each frame against a keyframe, so its rotation errors are
// the keyframe's, not the frame's: fused frame by frame as increments (the
// blend of heading_fusion.h), every frame's error counts anew and a vision
// weight trades the gyro's drift against that noise. Here a frame's vision
// rotation z is a measurement of yaw - key_yaw (the keyframe's yaw a clone
// of the state, taken when the keyframe changes: stochastic cloning), with
// its variance from the fit; the gyro predicts yaw with its bias, a random
// walk. So the heading follows the gyro within a keyframe, vision across
// them, and the bias is learned wherever vision is valid. Pure computation.
//   predict:  yaw += g - b dt;      P = F P F' + diag(gyro_noise^2 dt, bias_walk^2 dt, 0)
//   update:   z = yaw - key_yaw + n, n ~ N(0, R)
#pragma once

#include <cstdint>

namespace suelo::fusion {

struct HeadingFilterParams {
    // The gyro's rate noise density, rad/s/sqrt(Hz) (L3GD20H: 0.011 dps/sqrt(Hz)).
    double gyro_noise = 1.9e-4;
    // The bias's random walk, rad/s/sqrt(s): how fast it wanders after the
    // rest calibration (a MEMS gyro warming up: 0.02 dps/sqrt(s)).
    double bias_walk = 3.5e-4;
    // The bias's spread at the start (after the rest calibration), rad/s.
    double initial_bias_sigma = 0.2 * 0.017453292519943295;
    // Added to the fit's own standard deviation (its model leaves out the
    // patches' rotation and the floor's relief), rad.
    double vision_floor = 0.01 * 0.017453292519943295;
    double gate = 3.0;  // sigmas of the innovation a vision rotation may be off
};

class HeadingFilter {
  public:
    explicit HeadingFilter(const HeadingFilterParams& p = {});
    // The keyframe vision measures from became `key` (a new id): from this
    // frame on it is the previous frame, whose yaw the state holds now.
    void keyframe(uint64_t key);
    // One frame dt seconds on: the gyro's increment (bias not removed);
    // then, when has_vision, the rotation from the keyframe and its
    // variance (rad^2). Returns the yaw increment over the frame.
    double step(double dt, double gyro_dyaw, bool has_vision, double key_yaw, double key_var);
    double bias() const { return x_[1]; }
    double yaw_sigma() const;                        // rad, relative to the start
    uint64_t rejected() const { return rejected_; }  // vision rotations outside the gate

  private:
    void predict(double dt, double gyro_dyaw);
    void update(double key_yaw, double key_var);

    HeadingFilterParams p_;
    double x_[3] = {0, 0, 0};  // yaw, bias, keyframe's yaw
    double P_[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
    uint64_t key_ = ~0ull;
    uint64_t rejected_ = 0;
};

}  // namespace suelo::fusion
