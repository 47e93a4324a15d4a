// The firmware's configuration: one INI file (libinih), every key typed,
// documented with its unit, default and the origin of the default (an
// equation or table of the reference thesis where it has one). Unknown keys,
// malformed values, out-of-range numbers and duplicates are rejected with
// "file:line: section.key: reason"; nothing is silently ignored.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include "hal/datagram.h"

namespace suelo {

struct Config {
    struct Log {
        std::string level = "info";
    } log;
    struct Scheduler {
        int imu_rate_hz = 100;
        int integrator_period_ms = 100;
        int telemetry_rate_hz = 20;
        int imu_priority = 80;
        int frame_priority = 70;
        int integrator_priority = 75;
        int telemetry_priority = 0;
        int imu_cpu = -1;
        int frame_cpu = -1;
        bool lock_memory = true;
    } scheduler;
    struct Camera {
        std::string device = "/dev/video0";
        int width = 640;
        int height = 480;
        int fps = 90;
        double height_above_floor_m = 0.05;
        double fx = 420.0, fy = 420.0, cx = 319.5, cy = 239.5;
        double k1 = 0.0, k2 = 0.0, p1 = 0.0, p2 = 0.0;
        double mount_yaw_deg = 0.0;
        double mount_pitch_deg = 0.0, mount_roll_deg = 0.0;  // tilt off straight down
        double offset_x_m = 0.0, offset_y_m = 0.0;
        double vignetting_exponent = 2.0;
        bool jpeg_fast_idct = false;
        bool auto_exposure = false;
        int exposure_us = 2000;
        int gain = -1;
        int buffers = 6;
        int watchdog_ms = 500;
    } camera;
    struct Vo {
        std::string motion_model = "se2";
        int patch_size = 24;
        int search_area = 52;
        int sobel_threshold = 8;
        int min_edge_pixels = 16;
        double min_eigen = 50.0;
        int max_patches = 64;
        bool forward_backward = true;
        double rotation_gate_dps = 3.0;
        double rekey_shift_px = 10.0;
        double rekey_yaw_deg = 3.0;
        bool fixed_pattern_mask = true;
        std::string aligner = "default";
        std::string aligner_cost = "zero-mean";
        std::string frame_align = "off";  // off | weak | always (vo/frame_aligner.h)
        int frame_level = 3;
        int frame_iterations = 8;
        int frame_min_inliers = 12;
    } vo;
    struct Imu {
        std::string i2c_bus = "/dev/i2c-1";
        int gyro_address = 0x6b;
        int accel_address = 0x19;
        int mag_address = 0x1e;
        int calibration_samples = 200;
        double mag_offset_x = 0.0, mag_offset_y = 0.0, mag_offset_z = 0.0;
        double time_offset_ms = 0.0;  // IMU stamps minus camera stamps of the same instant
    } imu;
    struct Fusion {
        std::string mode = "ahrs";
        double lowpass_accel_alpha = 0.9;
        double lowpass_mag_alpha = 0.9;
        double lowpass_gyro_alpha = 0.6;
        double complementary_alpha = 0.8;
        double vision_weight = 0.6;
        double bias_time_constant_s = 3.0;
        double gyro_scale_time_constant_s = 60.0;  // 0: the gyro's scale is not estimated
        bool tilt_compensation = true;
        double tilt_time_constant_s = 1.0;
    } fusion;
    struct Motors {
        bool enabled = false;
        std::string gpio_chip = "gpiochip0";
        int in1_line = -1, in2_line = -1, in3_line = -1, in4_line = -1;
        std::string pwm = "sysfs";
        int pwm_chip = 0, ena_channel = 0, enb_channel = 1;
        int ena_line = -1, enb_line = -1;
        int pwm_frequency_hz = 1000;
        bool invert_left = false, invert_right = false;
        double wheel_base_m = 0.12;
        double max_wheel_speed_mps = 0.30;
        double max_speed_mps = 0.15;
        double max_turn_rate_dps = 90.0;
        double accel_mps2 = 0.5;
        double angular_accel_dps2 = 360.0;
        double motion_fraction = 0.5;
        double min_duty = 0.0;
        int deadman_ms = 300;
    } motors;
    struct Map {
        int max_keyframes = 2000;
        double node_spacing_mm = 4.0;
        double keyframe_spacing_mm = 8.0;
        double closure_radius_mm = 12.0;
        double recent_s = 5.0;
        double min_zncc = 0.75;
        double min_distinctness = 2.0;
        std::string start = "known";
    } map;
    struct Sim {
        std::string texture = "";  // PNG; empty: procedural
        double texel_mm = 0.1;
        double feature_mm = 0.4;
        int texture_size = 4096;
        int seed = 1;
        bool mjpeg = true;
        int jpeg_quality = 90;
        double noise = 1.5;
        double exposure_us = 2000;
        bool motion_blur = true;
        double exposure_drift = 0.04;
        double stall_every_s = 0.0;
        double stall_s = 0.25;
        double light_step_every_s = 0.0;
        double light_step_gain = 1.0;
        double light_step_offset = 0.0;
        double light = 1.0;
        double contrast = 1.0;
        double drop_rate = 0.0;
        double specular = 0.0;
        double shadow = 1.0;
        double relief_mm = 0.0;
        double relief_wavelength_mm = 15.0;
        double tile_mm = 0.0;
        std::string floor = "noise";  // noise | marble (the procedural floor)
        double marble_vein_mm = 40.0;
        double marble_vein_depth = 35.0;
        double grout_mm = 0.0;
        double grout_width_mm = 3.0;
        double grout_darkness = 0.5;
        double specular_px = 40.0;
        double gyro_scale_error = 0.0;
        double imu_delay_ms = 0.0;  // the simulated IMU's true stamping delay
        double wheel_slip = 0.02;
        double left_wheel_scale = 1.015;
        double right_wheel_scale = 0.990;
        double motor_time_constant_s = 0.06;
        double route_speed_mps = 0.05;
        double route_turn_rate_dps = 45.0;
    } sim;
    struct Telemetry {
        std::string udp_peer = "127.0.0.1:14550";
        std::string udp_format = "both";
        std::string udp_bind = "0.0.0.0:14555";
        std::string serial_port = "";
        int serial_baud = 115200;
        std::string serial_format = "text";
        std::string signing_key_file = "";
        int system_id = 1;
    } telemetry;
};

enum class KeyType { kInt, kDouble, kBool, kString, kChoice };

struct ConfigKey {
    const char* section;
    const char* name;
    KeyType type;
    void* (*field)(Config&);
    double min;  // kInt, kDouble
    double max;
    const char* choices;  // kChoice: "a|b|c"; kInt: "hex" prints in hex
    const char* unit;
    const char* doc;
    const char* source;  // where the default comes from
};

const std::vector<ConfigKey>& config_keys();

struct ConfigError {
    std::string file;
    int line = 0;
    std::string key;  // "section.name", or "" for syntax errors
    std::string reason;
    std::string str() const;  // "file:line: key: reason"
};

// Loads `path` over the defaults in `cfg`. Returns true when the file was
// read and every line was valid; otherwise errors lists every problem and
// cfg holds the defaults overlaid with the valid lines.
bool load_config_file(const std::string& path, Config& cfg, std::vector<ConfigError>& errors);
// The same from a string (tests, built-in presets); `name` is used in errors.
bool load_config_string(const std::string& text, const std::string& name, Config& cfg,
                        std::vector<ConfigError>& errors);
// Checks what the table cannot: relations between keys (e.g. patch smaller
// than its search area, distinct motor lines), the endpoints' syntax, and
// whatever else suelo run and sim would refuse before opening a device.
// Every program runs it, so `suelo config` refuses what they refuse.
bool validate_config(const Config& cfg, std::vector<ConfigError>& errors);

// telemetry.udp_peer and udp_bind as endpoints: 0, or -EINVAL with `error`
// naming the key. What open_telemetry_socket() (app/robot_devices.h) and validate_config() use.
int telemetry_endpoints(const Config& cfg, hal::Endpoint& local, hal::Endpoint& peer,
                        std::string& error);

// Writes the effective configuration as a commented INI file that loads back
// to the same values.
void print_config(const Config& cfg, FILE* out);
// The same, saved to `path` whole (every key, documented) through the
// durable writer (base/durable_file.h: the output checked first, a
// temporary, fsync, rename), so an interrupted save never leaves half a
// configuration and a failed one leaves the file as it was. False, with
// `error` naming the file, when it cannot be written.
bool save_config(const Config& cfg, const std::string& path, std::string& error);

}  // namespace suelo
