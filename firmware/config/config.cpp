#include "firmware/config/config.h"

#include "base/durable_file.h"
#include "base/input_file.h"
#include "hal/datagram.h"

#include <ini.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <set>
#include <sstream>

namespace suelo {
namespace {

#define FIELD(expr) [](Config& c) -> void* { return &c.expr; }

constexpr double kNoMin = -1e300;
constexpr double kNoMax = 1e300;

const std::vector<ConfigKey> kKeys = {
    {"log", "level", KeyType::kChoice, FIELD(log.level), 0, 0, "error|warn|info|debug", "",
     "Messages below this level are not printed.", "suelo"},

    {"scheduler", "imu_rate_hz", KeyType::kInt, FIELD(scheduler.imu_rate_hz), 10, 1000, nullptr,
     "Hz", "IMU sampling loop rate.", "thesis Sec. 5.3: sensors at 100 Hz"},
    {"scheduler", "integrator_period_ms", KeyType::kInt, FIELD(scheduler.integrator_period_ms), 1,
     1000, nullptr, "ms", "Period of the attitude integrator tick.",
     "thesis Sec. 5.1: 100 ms interrupt; Eqs. 5.38-5.40"},
    {"scheduler", "telemetry_rate_hz", KeyType::kInt, FIELD(scheduler.telemetry_rate_hz), 1, 50,
     nullptr, "Hz", "Pose stream rate (at most the 50 Hz of the link loop that sends it).",
     "suelo"},
    {"scheduler", "imu_priority", KeyType::kInt, FIELD(scheduler.imu_priority), 0, 99, nullptr, "",
     "SCHED_FIFO priority of the IMU loop (0: normal scheduling).", "suelo"},
    {"scheduler", "frame_priority", KeyType::kInt, FIELD(scheduler.frame_priority), 0, 99, nullptr,
     "", "SCHED_FIFO priority of the frame loop (0: normal scheduling).", "suelo"},
    {"scheduler", "integrator_priority", KeyType::kInt, FIELD(scheduler.integrator_priority), 0, 99,
     nullptr, "", "SCHED_FIFO priority of the integrator tick (0: normal scheduling).", "suelo"},
    {"scheduler", "telemetry_priority", KeyType::kInt, FIELD(scheduler.telemetry_priority), 0, 99,
     nullptr, "", "SCHED_FIFO priority of the telemetry loop (0: normal scheduling).", "suelo"},
    {"scheduler", "imu_cpu", KeyType::kInt, FIELD(scheduler.imu_cpu), -1, 63, nullptr, "",
     "CPU the IMU loop is pinned to (-1: any).", "suelo"},
    {"scheduler", "frame_cpu", KeyType::kInt, FIELD(scheduler.frame_cpu), -1, 63, nullptr, "",
     "CPU the frame loop is pinned to (-1: any).", "suelo"},
    {"scheduler", "lock_memory", KeyType::kBool, FIELD(scheduler.lock_memory), 0, 0, nullptr, "",
     "mlockall() at start so real-time loops never page-fault.", "suelo"},

    {"camera", "device", KeyType::kString, FIELD(camera.device), 0, 0, nullptr, "path",
     "V4L2 capture device.", "suelo"},
    {"camera", "width", KeyType::kInt, FIELD(camera.width), 64, 4096, nullptr, "px",
     "Capture width.", "OV7251: 640x480"},
    {"camera", "height", KeyType::kInt, FIELD(camera.height), 64, 4096, nullptr, "px",
     "Capture height.", "OV7251: 640x480"},
    {"camera", "fps", KeyType::kInt, FIELD(camera.fps), 1, 500, nullptr, "Hz",
     "Capture frame rate.", "thesis Sec. 6.3: recorded at 90 fps"},
    {"camera", "height_above_floor_m", KeyType::kDouble, FIELD(camera.height_above_floor_m), 0.005,
     2.0, nullptr, "m", "Optical centre above the floor; gives the metric scale.",
     "robot geometry (a few cm)"},

    {"camera", "fx", KeyType::kDouble, FIELD(camera.fx), 1.0, 10000.0, nullptr, "px",
     "Focal length x (suelo run; replays use the dataset's sensor.yaml).", "calibration"},
    {"camera", "fy", KeyType::kDouble, FIELD(camera.fy), 1.0, 10000.0, nullptr, "px",
     "Focal length y.", "calibration"},
    {"camera", "cx", KeyType::kDouble, FIELD(camera.cx), 0.0, 4096.0, nullptr, "px",
     "Principal point x.", "calibration (image centre)"},
    {"camera", "cy", KeyType::kDouble, FIELD(camera.cy), 0.0, 4096.0, nullptr, "px",
     "Principal point y.", "calibration (image centre)"},
    {"camera", "k1", KeyType::kDouble, FIELD(camera.k1), -2.0, 2.0, nullptr, "",
     "Radial distortion k1 (radial-tangential model).", "calibration"},
    {"camera", "k2", KeyType::kDouble, FIELD(camera.k2), -2.0, 2.0, nullptr, "",
     "Radial distortion k2.", "calibration"},
    {"camera", "p1", KeyType::kDouble, FIELD(camera.p1), -1.0, 1.0, nullptr, "",
     "Tangential distortion p1.", "calibration"},
    {"camera", "p2", KeyType::kDouble, FIELD(camera.p2), -1.0, 1.0, nullptr, "",
     "Tangential distortion p2.", "calibration"},
    {"camera", "mount_yaw_deg", KeyType::kDouble, FIELD(camera.mount_yaw_deg), -180.0, 180.0,
     nullptr, "deg",
     "Camera turned about its optical axis, counter-clockwise seen from above "
     "(0: image up = robot forward, image right = robot right).",
     "robot mounting"},
    {"camera", "mount_pitch_deg", KeyType::kDouble, FIELD(camera.mount_pitch_deg), -30.0, 30.0,
     nullptr, "deg",
     "Camera tilted about the body y axis (positive: the optical axis leans backwards), "
     "applied after the roll and before the yaw (R = Rz(yaw) Ry(pitch) Rx(roll)).",
     "robot mounting: 0 (suelo calibrate --squares measures it)"},
    {"camera", "mount_roll_deg", KeyType::kDouble, FIELD(camera.mount_roll_deg), -30.0, 30.0,
     nullptr, "deg", "Camera tilted about the body x axis (positive: leans to the left).",
     "robot mounting: 0 (suelo calibrate --squares measures it)"},
    {"camera", "offset_x_m", KeyType::kDouble, FIELD(camera.offset_x_m), -1.0, 1.0, nullptr, "m",
     "Camera ahead of the rotation axis.", "robot mounting (on the axis)"},
    {"camera", "offset_y_m", KeyType::kDouble, FIELD(camera.offset_y_m), -1.0, 1.0, nullptr, "m",
     "Camera left of the rotation axis.", "robot mounting (on the axis)"},
    {"camera", "vignetting_exponent", KeyType::kDouble, FIELD(camera.vignetting_exponent), 0.0, 4.0,
     nullptr, "", "Vignetting correction: gain (1 + r^2)^k, r the normalized radius (0: off).",
     "natural cos^4 falloff: k = 2"},
    {"camera", "jpeg_fast_idct", KeyType::kBool, FIELD(camera.jpeg_fast_idct), 0, 0, nullptr, "",
     "Decode MJPEG with libjpeg-turbo's fast integer IDCT (TJFLAG_FASTDCT) instead of the "
     "accurate one.",
     "suelo: 0.5 M fewer ARM instructions a frame, same accuracy (README, Measured)"},

    {"camera", "auto_exposure", KeyType::kBool, FIELD(camera.auto_exposure), 0, 0, nullptr, "",
     "Let the camera choose its exposure (off: the robot's LED lights the floor evenly).", "suelo"},
    {"camera", "exposure_us", KeyType::kInt, FIELD(camera.exposure_us), 10, 1000000, nullptr, "us",
     "Manual exposure time (V4L2 exposure_absolute, 100 us steps).",
     "suelo: short enough for no blur at 0.15 m/s"},
    {"camera", "gain", KeyType::kInt, FIELD(camera.gain), -1, 1000, nullptr, "",
     "Sensor gain (V4L2 gain control; -1: leave as the device has it).", "suelo"},
    {"camera", "buffers", KeyType::kInt, FIELD(camera.buffers), 4, 16, nullptr, "",
     "mmap capture buffers requested (the driver must grant at least 4).", "suelo"},
    {"camera", "watchdog_ms", KeyType::kInt, FIELD(camera.watchdog_ms), 50, 10000, nullptr, "ms",
     "No frame for this long: the camera is closed and reopened with back-off.", "suelo"},

    {"vo", "motion_model", KeyType::kChoice, FIELD(vo.motion_model), 0, 0, "se2|mean", "",
     "se2: robust rotation+translation fit; mean: the thesis's mean of patch shifts.",
     "thesis Eq. 5.20 (mean)"},
    {"vo", "patch_size", KeyType::kInt, FIELD(vo.patch_size), 8, 128, nullptr, "px",
     "Side m of a tracked patch.",
     "thesis Eq. 5.1, Table 6.2: 32; suelo: 24 (a larger patch under-reads turns: README)"},
    {"vo", "search_area", KeyType::kInt, FIELD(vo.search_area), 12, 256, nullptr, "px",
     "Side n of the search area around each patch (n > m).",
     "thesis Eqs. 5.1, 5.3, Table 6.2: 60; suelo: 52 (the same +/-14 px)"},
    {"vo", "sobel_threshold", KeyType::kInt, FIELD(vo.sobel_threshold), 1, 1020, nullptr,
     "grey levels", "Binarization threshold Delta on the Sobel responses.",
     "thesis Eqs. 5.12-5.13 (value not stated; 8 as its re-creation)"},
    {"vo", "min_edge_pixels", KeyType::kInt, FIELD(vo.min_edge_pixels), 0, 16384, nullptr, "pixels",
     "Selection threshold Theta on the count of edge pixels.",
     "thesis Eq. 5.16, Table 6.2: 8/16/24"},
    {"vo", "min_eigen", KeyType::kDouble, FIELD(vo.min_eigen), 0.0, 1e6, nullptr,
     "(Sobel units)^2 per pixel",
     "Smaller structure-tensor eigenvalue a patch needs (0: the thesis rule alone).",
     "suelo: rejects edge-only patches; 50 on rendered floors"},
    {"vo", "max_patches", KeyType::kInt, FIELD(vo.max_patches), 3, 128, nullptr, "",
     "Most patches tracked per keyframe, best conditioned first.", "suelo"},
    {"vo", "forward_backward", KeyType::kBool, FIELD(vo.forward_backward), 0, 0, nullptr, "",
     "Reject a track whose patch, searched back in the previous frame, does not return.",
     "suelo (forward-backward consistency)"},
    {"vo", "rotation_gate_dps", KeyType::kDouble, FIELD(vo.rotation_gate_dps), 0.0, 1000.0, nullptr,
     "deg/s", "mean mode: no translation integrated above this yaw rate.",
     "thesis Sec. 5.4: 3 deg/s"},

    {"vo", "rekey_shift_px", KeyType::kDouble, FIELD(vo.rekey_shift_px), 1.0, 200.0, nullptr, "px",
     "A new keyframe once the view has moved this far from the keyframe.",
     "suelo: 10 (the error grows per keyframe)"},
    {"vo", "rekey_yaw_deg", KeyType::kDouble, FIELD(vo.rekey_yaw_deg), 0.1, 45.0, nullptr, "deg",
     "A new keyframe once the view has turned this far (translation-only patches).",
     "suelo: 3 (README: in-patch rotation)"},

    {"vo", "fixed_pattern_mask", KeyType::kBool, FIELD(vo.fixed_pattern_mask), 0, 0, nullptr, "",
     "No patches where something stays put in the image while the floor moves (an LED "
     "reflection, the chassis shadow): learned over 11 s of motion.",
     "suelo (vo/fixed_pattern.h)"},
    {"vo", "aligner", KeyType::kChoice, FIELD(vo.aligner), 0, 0,
     "default|exhaustive|gradient|gauss-newton|inverse-compositional|levenberg-marquardt|pso", "",
     "Sub-pixel refinement after the integer search: default is the fixed-point "
     "inverse-compositional Lucas-Kanade; the others are the floating-point aligners of "
     "vo/aligners.h (suelo optimizers compares them).",
     "thesis Fig. 5.1, Eq. 5.18: 'Gauss-Newton, PSO, LM, etc'; Sec. 2.2"},
    {"vo", "aligner_cost", KeyType::kChoice, FIELD(vo.aligner_cost), 0, 0, "zero-mean|ssd", "",
     "Cost the non-default aligners minimize: zero-mean SSD (blind to a brightness offset) or "
     "plain SSD.",
     "thesis Eq. 5.17 (ssd); suelo: zero-mean"},
    {"vo", "frame_align", KeyType::kChoice, FIELD(vo.frame_align), 0, 0, "off|weak|always", "",
     "A second motion estimate from the whole (masked) frame on a coarse pyramid level, fused "
     "with the patches' by their information: weak = only where the patches have fewer than "
     "vo.frame_min_inliers or lost the view (it then bridges the frame), always = every frame.",
     "suelo (issue 23: polished tiles, faint marble)"},
    {"vo", "frame_level", KeyType::kInt, FIELD(vo.frame_level), 1, 4, nullptr, "",
     "Pyramid level of the whole-frame alignment (3: 80 x 60 of 640 x 480, 2: 160 x 120).",
     "suelo: 3 (the ARM budget)"},
    {"vo", "frame_iterations", KeyType::kInt, FIELD(vo.frame_iterations), 1, 50, nullptr, "",
     "Most Gauss-Newton steps of the whole-frame alignment.", "suelo"},
    {"vo", "frame_min_inliers", KeyType::kInt, FIELD(vo.frame_min_inliers), 0, 128, nullptr, "",
     "frame_align = weak: a patch estimate with fewer inliers gets the whole frame's too.",
     "suelo: 12 (the low-texture flag's)"},

    {"imu", "i2c_bus", KeyType::kString, FIELD(imu.i2c_bus), 0, 0, nullptr, "path",
     "i2c-dev bus of the IMU.", "suelo"},
    {"imu", "gyro_address", KeyType::kInt, FIELD(imu.gyro_address), 0x03, 0x77, "hex", "",
     "L3GD20H 7-bit address.", "L3GD20H datasheet: 0x6B (SA0 high)"},
    {"imu", "accel_address", KeyType::kInt, FIELD(imu.accel_address), 0x03, 0x77, "hex", "",
     "LSM303DLHC accelerometer 7-bit address.", "LSM303DLHC datasheet: 0x19"},
    {"imu", "mag_address", KeyType::kInt, FIELD(imu.mag_address), 0x03, 0x77, "hex", "",
     "LSM303DLHC magnetometer 7-bit address.", "LSM303DLHC datasheet: 0x1E"},
    {"imu", "calibration_samples", KeyType::kInt, FIELD(imu.calibration_samples), 10, 100000,
     nullptr, "samples", "Samples at rest for gyro bias and accelerometer offset.",
     "thesis Eqs. 5.22, 5.31"},

    {"imu", "mag_offset_x", KeyType::kDouble, FIELD(imu.mag_offset_x), -4.0, 4.0, nullptr, "gauss",
     "Magnetometer hard-iron offset, x (suelo calibrate-mag).", "calibration (0: none)"},
    {"imu", "mag_offset_y", KeyType::kDouble, FIELD(imu.mag_offset_y), -4.0, 4.0, nullptr, "gauss",
     "Magnetometer hard-iron offset, y.", "calibration (0: none)"},
    {"imu", "mag_offset_z", KeyType::kDouble, FIELD(imu.mag_offset_z), -4.0, 4.0, nullptr, "gauss",
     "Magnetometer hard-iron offset, z.", "calibration (0: none)"},
    {"imu", "time_offset_ms", KeyType::kDouble, FIELD(imu.time_offset_ms), -200.0, 200.0, nullptr,
     "ms",
     "The IMU's timestamps minus the camera's for the same instant (positive: the IMU is "
     "stamped late); subtracted from every IMU sample, and a frame waits this long for the "
     "samples that cover it (suelo calibrate).",
     "calibration (0: none)"},

    {"fusion", "mode", KeyType::kChoice, FIELD(fusion.mode), 0, 0, "ahrs|kalman|thesis|gyro|vision",
     "",
     "Heading source. ahrs: gyro and vision rotation blended frame by frame, gyro bias tracked; "
     "kalman: the gyro and vision's rotation from its keyframe in a Kalman filter "
     "(fusion/heading_filter.h); thesis: the "
     "thesis's low-pass + complementary chain with magnetometer on the 100 ms tick; gyro: "
     "integrated gyro alone; vision: the SE(2) fit's rotation alone.",
     "thesis Sec. 5.4 (thesis mode)"},
    {"fusion", "vision_weight", KeyType::kDouble, FIELD(fusion.vision_weight), 0.0, 1.0, nullptr,
     "", "ahrs mode: weight of the vision rotation in each frame's heading increment.",
     "suelo, tuned on rendered circuits"},
    {"fusion", "bias_time_constant_s", KeyType::kDouble, FIELD(fusion.bias_time_constant_s), 0.1,
     1000.0, nullptr, "s", "ahrs mode: time constant of the gyro-bias tracking against vision.",
     "suelo, tuned on rendered circuits"},
    {"fusion", "gyro_scale_time_constant_s", KeyType::kDouble,
     FIELD(fusion.gyro_scale_time_constant_s), 0.0, 3600.0, nullptr, "s",
     "ahrs mode: memory of the gyro scale-error fit against vision (0: no scale estimate).",
     "suelo"},
    {"fusion", "lowpass_accel_alpha", KeyType::kDouble, FIELD(fusion.lowpass_accel_alpha), 0.0,
     0.999, nullptr, "", "thesis mode: low-pass PB1 on the accelerometer.",
     "thesis Eq. 5.42, Table 5.1: PB1 = 0.9"},
    {"fusion", "lowpass_mag_alpha", KeyType::kDouble, FIELD(fusion.lowpass_mag_alpha), 0.0, 0.999,
     nullptr, "", "thesis mode: low-pass PB2 on the magnetometer.",
     "thesis Eq. 5.42, Table 5.1: PB2 = 0.9"},
    {"fusion", "lowpass_gyro_alpha", KeyType::kDouble, FIELD(fusion.lowpass_gyro_alpha), 0.0, 0.999,
     nullptr, "", "thesis mode: low-pass PB3 on the gyro.",
     "thesis Eq. 5.42, Table 5.1: PB3 = 0.6"},
    {"fusion", "complementary_alpha", KeyType::kDouble, FIELD(fusion.complementary_alpha), 0.0,
     0.999, nullptr, "", "thesis mode: complementary filter FC weight of the gyro angle.",
     "thesis Eq. 5.44, Table 5.1: FC = 0.8"},

    {"fusion", "tilt_compensation", KeyType::kBool, FIELD(fusion.tilt_compensation), 0, 0, nullptr,
     "", "Remove the floor shift caused by the chassis tilting between frames.",
     "suelo: height x tilt change"},
    {"fusion", "tilt_time_constant_s", KeyType::kDouble, FIELD(fusion.tilt_time_constant_s), 0.0,
     100.0, nullptr, "s", "Roll/pitch complementary filter: gyro below, accelerometer beyond.",
     "thesis Eq. 5.44 as a time constant"},

    {"motors", "enabled", KeyType::kBool, FIELD(motors.enabled), 0, 0, nullptr, "",
     "Drive the L298N (off: the firmware never touches the motor lines).", "suelo"},
    {"motors", "gpio_chip", KeyType::kString, FIELD(motors.gpio_chip), 0, 0, nullptr, "name|path",
     "GPIO chip of the direction lines (libgpiod).", "suelo"},
    {"motors", "in1_line", KeyType::kInt, FIELD(motors.in1_line), -1, 1023, nullptr, "",
     "Line offset wired to L298N IN1 (left motor, forward when high).", "suelo"},
    {"motors", "in2_line", KeyType::kInt, FIELD(motors.in2_line), -1, 1023, nullptr, "",
     "Line offset wired to IN2 (left motor, backward when high).", "suelo"},
    {"motors", "in3_line", KeyType::kInt, FIELD(motors.in3_line), -1, 1023, nullptr, "",
     "Line offset wired to IN3 (right motor, forward when high).", "suelo"},
    {"motors", "in4_line", KeyType::kInt, FIELD(motors.in4_line), -1, 1023, nullptr, "",
     "Line offset wired to IN4 (right motor, backward when high).", "suelo"},
    {"motors", "pwm", KeyType::kChoice, FIELD(motors.pwm), 0, 0, "sysfs|software", "",
     "ENA/ENB speed: Linux PWM channels, or software PWM on two GPIO lines.", "suelo"},
    {"motors", "pwm_chip", KeyType::kInt, FIELD(motors.pwm_chip), 0, 63, nullptr, "",
     "sysfs: /sys/class/pwm/pwmchipN.", "suelo"},
    {"motors", "ena_channel", KeyType::kInt, FIELD(motors.ena_channel), 0, 63, nullptr, "",
     "sysfs: PWM channel on ENA (left motor).", "suelo"},
    {"motors", "enb_channel", KeyType::kInt, FIELD(motors.enb_channel), 0, 63, nullptr, "",
     "sysfs: PWM channel on ENB (right motor).", "suelo"},
    {"motors", "ena_line", KeyType::kInt, FIELD(motors.ena_line), -1, 1023, nullptr, "",
     "software: GPIO line offset on ENA.", "suelo"},
    {"motors", "enb_line", KeyType::kInt, FIELD(motors.enb_line), -1, 1023, nullptr, "",
     "software: GPIO line offset on ENB.", "suelo"},
    {"motors", "pwm_frequency_hz", KeyType::kInt, FIELD(motors.pwm_frequency_hz), 10, 100000,
     nullptr, "Hz", "PWM frequency (software PWM: keep it at a few hundred Hz).",
     "L298N: up to 40 kHz"},
    {"motors", "invert_left", KeyType::kBool, FIELD(motors.invert_left), 0, 0, nullptr, "",
     "The left motor is wired the other way round.", "suelo"},
    {"motors", "invert_right", KeyType::kBool, FIELD(motors.invert_right), 0, 0, nullptr, "",
     "The right motor is wired the other way round.", "suelo"},
    {"motors", "wheel_base_m", KeyType::kDouble, FIELD(motors.wheel_base_m), 0.01, 2.0, nullptr,
     "m", "Distance between the wheels.", "suelo"},
    {"motors", "max_wheel_speed_mps", KeyType::kDouble, FIELD(motors.max_wheel_speed_mps), 0.01,
     10.0, nullptr, "m/s", "Wheel speed at 100 % duty.", "suelo"},
    {"motors", "max_speed_mps", KeyType::kDouble, FIELD(motors.max_speed_mps), 0.0, 10.0, nullptr,
     "m/s", "Forward speed limit (full MANUAL_CONTROL x).", "suelo"},
    {"motors", "max_turn_rate_dps", KeyType::kDouble, FIELD(motors.max_turn_rate_dps), 0.0, 1000.0,
     nullptr, "deg/s", "Turn rate limit (full MANUAL_CONTROL r).", "suelo"},
    {"motors", "accel_mps2", KeyType::kDouble, FIELD(motors.accel_mps2), 0.01, 100.0, nullptr,
     "m/s^2", "Ramp of the forward speed.", "suelo"},
    {"motors", "angular_accel_dps2", KeyType::kDouble, FIELD(motors.angular_accel_dps2), 1.0,
     100000.0, nullptr, "deg/s^2", "Ramp of the turn rate.", "suelo"},
    {"motors", "motion_fraction", KeyType::kDouble, FIELD(motors.motion_fraction), 0.0, 1.0,
     nullptr, "", "The four fixed motions run at this fraction of the limits.",
     "thesis Sec. 4: forward, back, turn cw/ccw"},
    {"motors", "min_duty", KeyType::kDouble, FIELD(motors.min_duty), 0.0, 0.9, nullptr, "",
     "Duty below which the motors stall (commands jump over it).", "suelo"},
    {"motors", "deadman_ms", KeyType::kInt, FIELD(motors.deadman_ms), 50, 5000, nullptr, "ms",
     "No valid drive command for this long: the motors stop.", "suelo"},

    {"sim", "texture", KeyType::kString, FIELD(sim.texture), 0, 0, nullptr, "path",
     "Floor texture for the simulator: a square PNG (power-of-two side); empty: procedural.",
     "suelo"},
    {"sim", "texel_mm", KeyType::kDouble, FIELD(sim.texel_mm), 0.01, 10.0, nullptr, "mm",
     "Floor size of one texture pixel (the texture's scale).", "suelo: ~ the camera's 0.12 mm/px"},
    {"sim", "feature_mm", KeyType::kDouble, FIELD(sim.feature_mm), 0.05, 50.0, nullptr, "mm",
     "Procedural texture: size of its finest grain.", "suelo"},
    {"sim", "texture_size", KeyType::kInt, FIELD(sim.texture_size), 256, 16384, nullptr, "texels",
     "Procedural texture side (a power of two; it repeats beyond).", "suelo: 4096 = 41 cm"},
    {"sim", "seed", KeyType::kInt, FIELD(sim.seed), 0, 1000000, nullptr, "",
     "Seed of the texture and of every noise source.", "suelo"},
    {"sim", "mjpeg", KeyType::kBool, FIELD(sim.mjpeg), 0, 0, nullptr, "",
     "Frames as MJPEG, as the UVC camera sends them (false: raw GREY).", "OV7251 module"},
    {"sim", "jpeg_quality", KeyType::kInt, FIELD(sim.jpeg_quality), 10, 100, nullptr, "",
     "MJPEG quality of the simulated camera.", "suelo"},
    {"sim", "noise", KeyType::kDouble, FIELD(sim.noise), 0.0, 50.0, nullptr, "grey levels",
     "Sensor noise, RMS.", "suelo"},
    {"sim", "exposure_us", KeyType::kDouble, FIELD(sim.exposure_us), 10.0, 20000.0, nullptr, "us",
     "Exposure time (motion blur).", "suelo"},
    {"sim", "motion_blur", KeyType::kBool, FIELD(sim.motion_blur), 0, 0, nullptr, "",
     "Average sub-frames over the exposure.", "suelo"},
    {"sim", "exposure_drift", KeyType::kDouble, FIELD(sim.exposure_drift), 0.0, 0.5, nullptr, "",
     "Relative brightness drift (a 7 s sine).", "suelo"},
    {"sim", "stall_every_s", KeyType::kDouble, FIELD(sim.stall_every_s), 0.0, 3600.0, nullptr, "s",
     "A camera stall (no frames for sim.stall_s) this often, the first one after as long "
     "(0: none).",
     "suelo: USB cameras stall for 0.15-0.3 s"},
    {"sim", "stall_s", KeyType::kDouble, FIELD(sim.stall_s), 0.0, 10.0, nullptr, "s",
     "How long each camera stall lasts.", "suelo"},
    {"sim", "light_step_every_s", KeyType::kDouble, FIELD(sim.light_step_every_s), 0.0, 3600.0,
     nullptr, "s",
     "The room light switches between normal and sim.light_step_gain/offset this often "
     "(0: never).",
     "suelo: light steps, auto-exposure"},
    {"sim", "light_step_gain", KeyType::kDouble, FIELD(sim.light_step_gain), 0.05, 4.0, nullptr, "",
     "Brightness factor of the other light.", "make_dataset.py light_steps: x0.55, x1.6"},
    {"sim", "light_step_offset", KeyType::kDouble, FIELD(sim.light_step_offset), -128.0, 128.0,
     nullptr, "grey levels", "Brightness offset of the other light.", "suelo"},
    {"sim", "light", KeyType::kDouble, FIELD(sim.light), 0.05, 4.0, nullptr, "",
     "The room light: a brightness factor (a dim room: 0.5-0.8).", "suelo"},
    {"sim", "contrast", KeyType::kDouble, FIELD(sim.contrast), 0.02, 2.0, nullptr, "",
     "Floor texture contrast around mid-grey.", "thesis's plastic table: 0.10-0.25"},
    {"sim", "drop_rate", KeyType::kDouble, FIELD(sim.drop_rate), 0.0, 0.9, nullptr, "",
     "Fraction of frames lost at random.", "suelo"},
    {"sim", "specular", KeyType::kDouble, FIELD(sim.specular), 0.0, 255.0, nullptr, "grey levels",
     "An LED's or lamp's reflection fixed in the image (Gaussian, sigma sim.specular_px at "
     "(420, 160)).",
     "glossy floors"},
    {"sim", "shadow", KeyType::kDouble, FIELD(sim.shadow), 0.0, 1.0, nullptr, "",
     "The chassis shadow: the bottom 90 rows darkened to this fraction (1: none).", "suelo"},
    {"sim", "relief_mm", KeyType::kDouble, FIELD(sim.relief_mm), 0.0, 10.0, nullptr, "mm",
     "Floor bumps of +-this height (each patch sees its own scale; 0: flat).", "suelo"},
    {"sim", "relief_wavelength_mm", KeyType::kDouble, FIELD(sim.relief_wavelength_mm), 1.0, 1000.0,
     nullptr, "mm", "Distance from bump to bump of the floor relief.", "suelo"},
    {"sim", "tile_mm", KeyType::kDouble, FIELD(sim.tile_mm), 0.0, 1000.0, nullptr, "mm",
     "The floor texture repeats every this many mm (tiles, a woven carpet; 0: never).", "suelo"},
    {"sim", "floor", KeyType::kChoice, FIELD(sim.floor), 0, 0, "noise|marble", "",
     "The procedural floor (without sim.texture): value noise, or polished marble (faint veins "
     "on a pale ground, as make_dataset.py's texture=\"marble\").",
     "suelo; issue 23 (polished tiles)"},
    {"sim", "marble_vein_mm", KeyType::kDouble, FIELD(sim.marble_vein_mm), 1.0, 1000.0, nullptr,
     "mm", "sim.floor = marble: distance between its veins.", "make_dataset.py: ~39 mm"},
    {"sim", "marble_vein_depth", KeyType::kDouble, FIELD(sim.marble_vein_depth), 0.0, 200.0,
     nullptr, "grey levels", "sim.floor = marble: how much darker a vein is than the ground (210).",
     "make_dataset.py: 35"},
    {"sim", "grout_mm", KeyType::kDouble, FIELD(sim.grout_mm), 0.0, 2000.0, nullptr, "mm",
     "Tile joints every this many mm along both axes, from the floor's origin (0: none).",
     "suelo; make_dataset.py grout=[P,W,D]"},
    {"sim", "grout_width_mm", KeyType::kDouble, FIELD(sim.grout_width_mm), 0.1, 100.0, nullptr,
     "mm", "Width of a tile joint.", "make_dataset.py grout W"},
    {"sim", "grout_darkness", KeyType::kDouble, FIELD(sim.grout_darkness), 0.0, 1.0, nullptr, "",
     "A joint darkens the floor by this fraction.", "make_dataset.py grout D"},
    {"sim", "specular_px", KeyType::kDouble, FIELD(sim.specular_px), 2.0, 1000.0, nullptr, "px",
     "Sigma of sim.specular's reflection (a lamp on polished tiles: broad).", "suelo: 40"},
    {"sim", "gyro_scale_error", KeyType::kDouble, FIELD(sim.gyro_scale_error), -0.1, 0.1, nullptr,
     "", "The gyro reads (1 + this) times the true rate (datasheet sensitivity tolerance).",
     "suelo"},
    {"sim", "imu_delay_ms", KeyType::kDouble, FIELD(sim.imu_delay_ms), 0.0, 200.0, nullptr, "ms",
     "The simulated IMU stamps each sample this much later than the motion it measured (the "
     "truth; imu.time_offset_ms is what the firmware is told).",
     "suelo (0: none)"},
    {"sim", "wheel_slip", KeyType::kDouble, FIELD(sim.wheel_slip), 0.0, 0.5, nullptr, "",
     "Relative wheel-speed noise (1 s correlation).", "suelo"},
    {"sim", "left_wheel_scale", KeyType::kDouble, FIELD(sim.left_wheel_scale), 0.5, 1.5, nullptr,
     "", "Left wheel speed per commanded speed.", "suelo"},
    {"sim", "right_wheel_scale", KeyType::kDouble, FIELD(sim.right_wheel_scale), 0.5, 1.5, nullptr,
     "", "Right wheel speed per commanded speed.", "suelo"},
    {"sim", "motor_time_constant_s", KeyType::kDouble, FIELD(sim.motor_time_constant_s), 0.0, 2.0,
     nullptr, "s", "Motor lag (first order).", "suelo"},
    {"sim", "route_speed_mps", KeyType::kDouble, FIELD(sim.route_speed_mps), 0.005, 1.0, nullptr,
     "m/s", "Route follower: forward speed.", "thesis circuits: 2.5-3 cm/s"},
    {"sim", "route_turn_rate_dps", KeyType::kDouble, FIELD(sim.route_turn_rate_dps), 1.0, 360.0,
     nullptr, "deg/s", "Route follower: turn rate in place.", "thesis circuits: 30 deg/s"},

    {"map", "max_keyframes", KeyType::kInt, FIELD(map.max_keyframes), 16, 1000000, nullptr, "",
     "Floor map memory budget: keyframes kept (12 KB each at the robot's camera).", "suelo"},
    {"map", "node_spacing_mm", KeyType::kDouble, FIELD(map.node_spacing_mm), 0.5, 100.0, nullptr,
     "mm", "Travel between two frames the floor map looks at (or 5 deg of turn).", "suelo"},
    {"map", "keyframe_spacing_mm", KeyType::kDouble, FIELD(map.keyframe_spacing_mm), 1.0, 100.0,
     nullptr, "mm", "No new keyframe closer than this to a mapped one.", "suelo"},
    {"map", "closure_radius_mm", KeyType::kDouble, FIELD(map.closure_radius_mm), 1.0, 100.0,
     nullptr, "mm", "Keyframes this near the estimate are tried for a loop closure.", "suelo"},
    {"map", "recent_s", KeyType::kDouble, FIELD(map.recent_s), 0.5, 3600.0, nullptr, "s",
     "A closure needs keyframes at least this old (an earlier pass).", "suelo"},
    {"map", "min_zncc", KeyType::kDouble, FIELD(map.min_zncc), 0.3, 0.99, nullptr, "",
     "A closure's aligned floors must correlate at least this well.", "suelo"},
    {"map", "min_distinctness", KeyType::kDouble, FIELD(map.min_distinctness), 1.0, 100.0, nullptr,
     "",
     "A closure's correlation peak: at most 1/this of the next peak's error "
     "1 - ZNCC (repeating floors have several).",
     "suelo"},
    {"map", "start", KeyType::kChoice, FIELD(map.start), 0, 0, "known|unknown", "",
     "With --map: the robot starts at the map's origin (known), or anywhere on the mapped "
     "floor (unknown: it searches the whole map, any heading, and publishes the map pose once "
     "it has found and confirmed where it is).",
     "suelo"},

    {"telemetry", "udp_peer", KeyType::kString, FIELD(telemetry.udp_peer), 0, 0, nullptr,
     "ipv4:port", "Where the pose stream is sent (empty: no UDP).", "MAVLink GCS port 14550"},
    {"telemetry", "udp_format", KeyType::kChoice, FIELD(telemetry.udp_format), 0, 0,
     "both|mavlink|text", "", "UDP stream: MAVLink 2, text lines, or both (separate datagrams).",
     "suelo"},
    {"telemetry", "udp_bind", KeyType::kString, FIELD(telemetry.udp_bind), 0, 0, nullptr,
     "ipv4:port", "Local address of the UDP socket: drive commands arrive here.", "suelo"},
    {"telemetry", "serial_port", KeyType::kString, FIELD(telemetry.serial_port), 0, 0, nullptr,
     "path", "Serial port for the pose stream (empty: no serial).", "suelo"},
    {"telemetry", "serial_baud", KeyType::kInt, FIELD(telemetry.serial_baud), 9600, 921600, nullptr,
     "baud",
     "Serial speed, 8N1 (9600, 19200, 38400, 57600, 115200, 230400, 460800, "
     "921600).",
     "suelo"},
    {"telemetry", "serial_format", KeyType::kChoice, FIELD(telemetry.serial_format), 0, 0,
     "text|mavlink|both", "", "Serial stream: text lines, MAVLink 2, or both.", "suelo"},
    {"telemetry", "signing_key_file", KeyType::kString, FIELD(telemetry.signing_key_file), 0, 0,
     nullptr, "path",
     "MAVLink 2 signing key (64 hex digits, mode 0600; `suelo keygen`). Empty: drive commands "
     "are refused.",
     "MAVLink 2 message signing"},
    {"telemetry", "system_id", KeyType::kInt, FIELD(telemetry.system_id), 1, 255, nullptr, "",
     "MAVLink system id of the robot (MANUAL_CONTROL must target it).", "MAVLink: 1"},
};

#undef FIELD

bool choice_ok(const char* choices, const std::string& v) {
    std::stringstream ss(choices);
    std::string c;
    while (std::getline(ss, c, '|'))
        if (c == v) return true;
    return false;
}

// Each apply_*: "" when the value is accepted and stored in `field`, else
// the reason.
std::string apply_int(const ConfigKey& k, int* field, const char* value) {
    // Base 10 (strtoll's base 0 read "010" as 8); addresses also in hex with
    // 0x, as --print writes them.
    const bool hex = k.choices && std::strcmp(k.choices, "hex") == 0 &&
                     (std::strncmp(value, "0x", 2) == 0 || std::strncmp(value, "0X", 2) == 0);
    char* end = nullptr;
    errno = 0;
    const long long v = std::strtoll(hex ? value + 2 : value, &end, hex ? 16 : 10);
    if (hex && (value[2] == '\0' || value[2] == '+' || value[2] == '-' || value[2] == ' '))
        return std::string("not an integer: '") + value + "'";
    if (*value == '\0' || *end != '\0' || errno == ERANGE)
        return std::string("not an integer: '") + value + "'";
    if (v < k.min || v > k.max) {
        std::ostringstream os;
        os << v << " out of range [" << static_cast<long long>(k.min) << ", "
           << static_cast<long long>(k.max) << "]";
        return os.str();
    }
    *field = static_cast<int>(v);
    return "";
}

std::string apply_double(const ConfigKey& k, double* field, const char* value) {
    // Decimal only: strtod also reads hex floats (0x10, 0x1p-3) and
    // "infinity", which no setting of suelo is written as.
    if (std::strspn(value, "0123456789.eE+-") != std::strlen(value))
        return std::string("not a decimal number: '") + value + "'";
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(value, &end);
    if (*value == '\0' || *end != '\0' || errno == ERANGE || !std::isfinite(v))
        return std::string("not a number: '") + value + "'";
    if (v < k.min || v > k.max) {
        std::ostringstream os;
        os << value << " out of range [" << k.min << ", " << k.max << "]";
        return os.str();
    }
    *field = v;
    return "";
}

std::string apply_bool(bool* field, const char* value) {
    static const char* kTrue[] = {"true", "yes", "on", "1"};
    static const char* kFalse[] = {"false", "no", "off", "0"};
    for (const char* t : kTrue)
        if (std::strcmp(value, t) == 0) return *field = true, "";
    for (const char* f : kFalse)
        if (std::strcmp(value, f) == 0) return *field = false, "";
    return std::string("not a boolean (true/false): '") + value + "'";
}

std::string apply_string(std::string* field, const char* value) {
    // `key = ;x` reads back as an empty value with a comment, so a value
    // starting a comment could not survive --print
    // (tests/fuzz/found/config/semicolon-value).
    if (value[0] == ';' || value[0] == '#')
        return "a value may not start with ';' or '#' (it would read as a comment)";
    *field = value;
    return "";
}

// Returns "" when the value is accepted and stored, else the reason.
std::string apply(const ConfigKey& k, Config& cfg, const char* value) {
    void* field = k.field(cfg);
    switch (k.type) {
        case KeyType::kInt:
            return apply_int(k, static_cast<int*>(field), value);
        case KeyType::kDouble:
            return apply_double(k, static_cast<double*>(field), value);
        case KeyType::kBool:
            return apply_bool(static_cast<bool*>(field), value);
        case KeyType::kChoice:
            if (!choice_ok(k.choices, value))
                return std::string("'") + value + "' is not one of " + k.choices;
            *static_cast<std::string*>(field) = value;
            return "";
        case KeyType::kString:
            return apply_string(static_cast<std::string*>(field), value);
    }
    return "unsupported key type";
}

struct ParseState {
    const std::string* text;
    size_t pos = 0;
    int line = 0;  // line being parsed, 1-based
    std::string name;
    Config* cfg;
    std::vector<ConfigError>* errors;
    std::set<std::string> seen;
};

// What inih would take silently and suelo refuses, in one raw line of n
// characters: text after a section header ("[camera] junk" read as
// [camera]). An inline comment starts with ';' or '#' after whitespace: inih
// strips the ';' one itself, the '#' one is cut here, so both read alike.
// An indented line is an indented key, as git's config files have them
// (inih would continue the previous key's value with it: "sim.specular:
// set twice" for an indented "specular_px = 120" under "specular = 40").
// "" or the reason.
std::string check_line(char* str, int& n) {
    int i = 0;
    while (i < n && (str[i] == ' ' || str[i] == '\t'))
        ++i;
    std::memmove(str, str + i, static_cast<size_t>(n - i));
    n -= i;
    i = 0;
    if (i == n || str[i] == ';' || str[i] == '#') return "";  // blank or a comment
    for (int k = i + 1; k < n; ++k)
        if (str[k] == '#' && (str[k - 1] == ' ' || str[k - 1] == '\t')) {
            n = k;
            break;
        }
    if (str[i] != '[') return "";
    const char* close = static_cast<const char*>(std::memchr(str + i, ']', n - i));
    if (!close) return "";  // inih reports the syntax error
    for (const char* c = close + 1; c < str + n && *c != ';'; ++c)
        if (*c != ' ' && *c != '\t' && *c != '\r')
            return "text after the section header: expected only '[section]' on its line";
    return "";
}

char* string_reader(char* str, int num, void* stream) {
    auto* st = static_cast<ParseState*>(stream);
    if (st->pos >= st->text->size() || num <= 1) return nullptr;
    ++st->line;
    int n = 0;
    bool ended = false;
    while (st->pos < st->text->size()) {
        const char c = (*st->text)[st->pos++];
        if (c == '\n') {
            ended = true;
            break;
        }
        if (n < num - 2) {
            str[n++] = c;
        } else {
            n = num;  // too long: note it, drop the rest of the line
        }
    }
    if (n >= num) {
        // A cut line would be parsed as something else: report it and hand
        // the parser an empty line instead.
        st->errors->push_back(ConfigError{
            st->name, st->line, "", "line longer than " + std::to_string(num - 2) + " characters"});
        n = 0;
    }
    if (const std::string why = check_line(str, n); !why.empty()) {
        st->errors->push_back(ConfigError{st->name, st->line, "", why});
        n = 0;
    }
    (void)ended;
    str[n++] = '\n';
    str[n] = '\0';
    return str;
}

int handler(void* user, const char* section, const char* name, const char* value) {
    auto* st = static_cast<ParseState*>(user);
    const std::string key = std::string(section) + "." + name;
    auto fail = [&](const std::string& reason) {
        st->errors->push_back(ConfigError{st->name, st->line, key, reason});
        return 0;
    };
    const ConfigKey* k = nullptr;
    for (const auto& c : config_keys())
        if (std::strcmp(c.section, section) == 0 && std::strcmp(c.name, name) == 0) k = &c;
    if (!k) return fail(*section ? "unknown key" : "key outside any [section]");
    if (!st->seen.insert(key).second) return fail("set twice");
    const std::string why = apply(*k, *st->cfg, value);
    return why.empty() ? 1 : fail(why);
}

void format_value(const ConfigKey& k, Config& cfg, std::ostream& os) {
    void* f = k.field(cfg);
    switch (k.type) {
        case KeyType::kInt:
            if (k.choices && std::strcmp(k.choices, "hex") == 0) {
                char buf[16];
                std::snprintf(buf, sizeof buf, "0x%02x", *static_cast<int*>(f));
                os << buf;
            } else {
                os << *static_cast<int*>(f);
            }
            break;
        case KeyType::kDouble: {
            char buf[40];
            const double v = *static_cast<double*>(f);
            std::snprintf(buf, sizeof buf, "%.15g", v);
            if (std::strtod(buf, nullptr) != v) std::snprintf(buf, sizeof buf, "%.17g", v);
            os << buf;
            break;
        }
        case KeyType::kBool:
            os << (*static_cast<bool*>(f) ? "true" : "false");
            break;
        case KeyType::kChoice:
        case KeyType::kString:
            os << *static_cast<std::string*>(f);
            break;
    }
}

// Comment text wrapped at 78 columns (lines must stay short to load back).
void print_wrapped(FILE* out, const char* text) {
    std::istringstream words(text);
    std::string word, line;
    while (words >> word) {
        if (!line.empty() && line.size() + 1 + word.size() > 76) {
            std::fprintf(out, "# %s\n", line.c_str());
            line.clear();
        }
        line += (line.empty() ? "" : " ") + word;
    }
    if (!line.empty()) std::fprintf(out, "# %s\n", line.c_str());
}

void validate_endpoints(const Config& cfg, std::vector<ConfigError>& errors) {
    hal::Endpoint local, peer;
    std::string why;
    if (telemetry_endpoints(cfg, local, peer, why) != 0) {
        const size_t colon = why.find(": ");
        errors.push_back(ConfigError{"config", 0, why.substr(0, colon), why.substr(colon + 2)});
    }
}

// The motor lines as suelo run opens them: each set, none shared (two
// directions on one GPIO line would drive the bridge against itself).
void validate_motor_lines(const Config& cfg, std::vector<ConfigError>& errors) {
    const auto& m = cfg.motors;
    const bool soft = m.pwm == "software";
    const int lines[] = {m.in1_line, m.in2_line, m.in3_line, m.in4_line, m.ena_line, m.enb_line};
    const char* names[] = {"motors.in1_line", "motors.in2_line", "motors.in3_line",
                           "motors.in4_line", "motors.ena_line", "motors.enb_line"};
    const int used = soft ? 6 : 4;
    for (int i = 0; i < 4; ++i)
        if (lines[i] < 0)
            errors.push_back(
                ConfigError{"config", 0, names[i], "must be set when motors.enabled is true"});
    if (soft && (m.ena_line < 0 || m.enb_line < 0))
        errors.push_back(ConfigError{"config", 0, "motors.ena_line",
                                     "motors.pwm = software needs ena_line and enb_line"});
    if (!soft && m.ena_channel == m.enb_channel)
        errors.push_back(ConfigError{"config", 0, "motors.enb_channel",
                                     "ENA and ENB cannot share one PWM channel"});
    for (int i = 0; i < used; ++i)
        for (int j = 0; j < i; ++j)
            if (lines[i] >= 0 && lines[i] == lines[j]) {  // the first owner only
                errors.push_back(ConfigError{
                    "config", 0, names[i],
                    "line " + std::to_string(lines[i]) + " is already " + names[j] + "'s"});
                break;
            }
}

}  // namespace

int telemetry_endpoints(const Config& cfg, hal::Endpoint& local, hal::Endpoint& peer,
                        std::string& error) {
    local = peer = hal::Endpoint{};
    const std::string& p = cfg.telemetry.udp_peer;
    const std::string& b = cfg.telemetry.udp_bind;
    if (!p.empty() && hal::parse_endpoint(p.c_str(), 14550, peer) != 0) {
        error = "telemetry.udp_peer: expected ipv4[:port] (port 1-65535), got '" + p + "'";
        return -EINVAL;
    }
    if (!b.empty() && hal::parse_bind_endpoint(b.c_str(), local) != 0) {
        error = "telemetry.udp_bind: expected ipv4[:port] (port 0-65535), got '" + b + "'";
        return -EINVAL;
    }
    return 0;
}

const std::vector<ConfigKey>& config_keys() {
    return kKeys;
}

std::string ConfigError::str() const {
    std::ostringstream os;
    os << file;
    if (line > 0) os << ":" << line;
    os << ": ";
    if (!key.empty()) os << key << ": ";
    os << reason;
    return os.str();
}

bool load_config_string(const std::string& text, const std::string& name, Config& cfg,
                        std::vector<ConfigError>& errors) {
    // The parser works on C strings: what follows a NUL would be dropped
    // without a word, so a file holding one is refused.
    if (const size_t nul = text.find('\0'); nul != std::string::npos) {
        const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + nul, '\n'));
        errors.push_back(ConfigError{name, line, "", "a NUL byte: not a text file"});
        return false;
    }
    // CR-only line ends (an old Mac editor) make the file one line, every
    // setting after the first header silently lost: refused, naming where.
    for (size_t i = 0; i < text.size(); ++i)
        if (text[i] == '\r' && (i + 1 == text.size() || text[i + 1] != '\n')) {
            const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + i, '\n'));
            errors.push_back(ConfigError{name, line, "",
                                         "a carriage return without a line feed: line ends must "
                                         "be '\\n' or '\\r\\n'"});
            return false;
        }
    ParseState st;
    st.text = &text;
    st.name = name;
    st.cfg = &cfg;
    st.errors = &errors;
    const size_t before = errors.size();
    const int r = ini_parse_stream(string_reader, &st, handler, &st);
    if (r > 0) {
        // inih reports the first failing line; a syntax error never reached
        // the handler, so it is not listed yet.
        bool listed = false;
        for (size_t i = before; i < errors.size(); ++i)
            listed |= errors[i].line == r;
        if (!listed)
            errors.push_back(
                ConfigError{name, r, "", "syntax error: expected 'key = value' or '[section]'"});
    } else if (r < 0) {
        errors.push_back(ConfigError{name, 0, "", "parser out of memory"});
    }
    return errors.size() == before;
}

bool load_config_file(const std::string& path, Config& cfg, std::vector<ConfigError>& errors) {
    std::string text, error;
    if (!read_input_file(path, InputKind::kConfig, text, error)) {
        // error is "path: reason"; the ConfigError carries the path itself.
        errors.push_back(ConfigError{path, 0, "", error.substr(path.size() + 2)});
        return false;
    }
    return load_config_string(text, path, cfg, errors);
}

bool validate_config(const Config& cfg, std::vector<ConfigError>& errors) {
    const size_t before = errors.size();
    if (cfg.vo.search_area <= cfg.vo.patch_size)
        errors.push_back(ConfigError{"config", 0, "vo.search_area",
                                     "must be larger than vo.patch_size (thesis Eq. 5.3: m < n)"});
    if (cfg.vo.min_edge_pixels > cfg.vo.patch_size * cfg.vo.patch_size)
        errors.push_back(
            ConfigError{"config", 0, "vo.min_edge_pixels",
                        "larger than the pixels in a patch: nothing could be selected"});
    validate_endpoints(cfg, errors);
    if (cfg.motors.enabled) validate_motor_lines(cfg, errors);
    // Between two stalls the camera sends ten frames at least: a stall as
    // long as its period never ends, one a hair shorter leaves windows of
    // 0.1 ms that no frame falls in (the same, for ever).
    if (cfg.sim.stall_every_s > 0 && cfg.sim.stall_s > 0 &&
        cfg.sim.stall_every_s - cfg.sim.stall_s < 10.0 / cfg.camera.fps)
        errors.push_back(ConfigError{"config", 0, "sim.stall_s",
                                     "must leave ten frames (10 / camera.fps) before the next "
                                     "stall, sim.stall_every_s after it began (else the camera "
                                     "would send no frame again)"});
    const int n = cfg.sim.texture_size;  // suelo sim's procedural floor
    if ((n & (n - 1)) != 0)
        errors.push_back(ConfigError{"config", 0, "sim.texture_size",
                                     std::to_string(n) + " is not a power of two"});
    if (cfg.sim.relief_mm * 1e-3 >= 0.3 * cfg.camera.height_above_floor_m)
        errors.push_back(ConfigError{
            "config", 0, "sim.relief_mm",
            "bumps must stay under 30 % of camera.height_above_floor_m (the camera would touch "
            "them)"});
    if (cfg.sim.tile_mm > 0.0 && cfg.sim.tile_mm < 4.0 * cfg.sim.texel_mm)
        errors.push_back(ConfigError{"config", 0, "sim.tile_mm",
                                     "a tile must be at least 4 texels (sim.texel_mm) wide"});
    static const int kBauds[] = {9600, 19200, 38400, 57600, 115200, 230400, 460800, 921600};
    bool baud_ok = false;
    for (int b : kBauds)
        baud_ok |= cfg.telemetry.serial_baud == b;
    if (!baud_ok)
        errors.push_back(ConfigError{
            "config", 0, "telemetry.serial_baud",
            std::to_string(cfg.telemetry.serial_baud) + " is not a standard serial speed"});
    return errors.size() == before;
}

void print_config(const Config& cfg_in, FILE* out) {
    Config cfg = cfg_in;
    Config defaults;
    const char* section = "";
    std::fprintf(out, "# suelo configuration (suelo config --print)\n");
    for (const auto& k : config_keys()) {
        if (std::strcmp(section, k.section) != 0) {
            section = k.section;
            std::fprintf(out, "\n[%s]\n", section);
        }
        std::ostringstream value, def;
        format_value(k, cfg, value);
        format_value(k, defaults, def);
        print_wrapped(out, k.doc);
        std::fprintf(
            out, "# %s%s%sdefault %s (%s)", k.unit, *k.unit ? ", " : "",
            k.type == KeyType::kChoice ? (std::string("one of ") + k.choices + ", ").c_str() : "",
            def.str().c_str(), k.source);
        if (k.type == KeyType::kInt || k.type == KeyType::kDouble) {
            std::ostringstream range;
            range << k.min << " .. " << k.max;
            std::fprintf(out, ", range %s", range.str().c_str());
        }
        std::fprintf(out, "\n%s = %s\n", k.name, value.str().c_str());
    }
}

bool save_config(const Config& cfg, const std::string& path, std::string& error) {
    DurableFile f;
    if (!f.open(path, error)) return false;
    print_config(cfg, f.stream());
    return f.commit(error);
}

}  // namespace suelo
