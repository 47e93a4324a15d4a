#include "firmware/robot/pipeline_config.h"

#include <cmath>
#include <cstring>

namespace suelo {

void set_frame_rate(PipelineParams& p, double fps) {
    p.frame_interval = static_cast<hal::TimeNs>(std::llround(1e9 / fps));
    p.vo.fixed_pattern.frames = vo::fixed_pattern_frames(fps);
}

namespace {

// vo.* and the camera's model: what the visual odometry runs with.
void set_vo_params(const Config& cfg, const CameraGeometry& camera, vo::VoParams& vo) {
    vo.camera = camera;
    vo.selector.patch = cfg.vo.patch_size;
    vo.selector.area = cfg.vo.search_area;
    vo.selector.sobel_threshold = cfg.vo.sobel_threshold;
    vo.selector.min_edge_pixels = cfg.vo.min_edge_pixels;
    vo.selector.min_eigen = cfg.vo.min_eigen;
    vo.selector.max_patches = cfg.vo.max_patches;
    vo.forward_backward = cfg.vo.forward_backward;
    vo.rekey_shift_px = cfg.vo.rekey_shift_px;
    vo.rekey_yaw_deg = cfg.vo.rekey_yaw_deg;
    vo.fixed_pattern.enabled = cfg.vo.fixed_pattern_mask;
    vo.tracker.patch = cfg.vo.patch_size;
    // The search area's slack, (n - m) / 2 at full resolution, searched at half.
    vo.tracker.coarse_radius = (cfg.vo.search_area - cfg.vo.patch_size) / 4;
    // The key table admits only their names.
    vo::parse_aligner(cfg.vo.aligner.c_str(), vo.aligner);
    vo::parse_align_cost(cfg.vo.aligner_cost.c_str(), vo.align.cost);
    vo.model = cfg.vo.motion_model == "mean" ? vo::MotionModel::kMean : vo::MotionModel::kSe2;
    vo.frame.mode = cfg.vo.frame_align == "always" ? vo::FrameAlignMode::kAlways
                    : cfg.vo.frame_align == "weak" ? vo::FrameAlignMode::kWeak
                                                   : vo::FrameAlignMode::kOff;
    vo.frame.level = cfg.vo.frame_level;
    vo.frame.iterations = cfg.vo.frame_iterations;
    vo.frame.min_inliers = cfg.vo.frame_min_inliers;
}

// fusion.* and the IMU's: where the heading comes from, the filters'
// constants, the tilt.
void set_fusion_params(const Config& cfg, bool use_imu, PipelineParams& p) {
    p.tilt_compensation = cfg.fusion.tilt_compensation;
    p.tilt_time_constant_s = cfg.fusion.tilt_time_constant_s;
    p.calibration_samples = cfg.imu.calibration_samples;
    p.imu_time_offset = static_cast<hal::TimeNs>(std::llround(cfg.imu.time_offset_ms * 1e6));
    p.use_imu = use_imu;
    p.heading = !p.use_imu                    ? HeadingSource::kVision
                : cfg.fusion.mode == "thesis" ? HeadingSource::kThesis
                : cfg.fusion.mode == "gyro"   ? HeadingSource::kGyro
                : cfg.fusion.mode == "vision" ? HeadingSource::kVision
                : cfg.fusion.mode == "kalman" ? HeadingSource::kFiltered
                                              : HeadingSource::kFused;
    p.heading_fusion.vision_weight = cfg.fusion.vision_weight;
    p.thesis.pb1 = cfg.fusion.lowpass_accel_alpha;
    p.thesis.pb2 = cfg.fusion.lowpass_mag_alpha;
    p.thesis.pb3 = cfg.fusion.lowpass_gyro_alpha;
    p.thesis.fc = cfg.fusion.complementary_alpha;
    p.thesis.mag_offset[0] = cfg.imu.mag_offset_x;
    p.thesis.mag_offset[1] = cfg.imu.mag_offset_y;
    p.thesis.mag_offset[2] = cfg.imu.mag_offset_z;
    p.heading_fusion.bias_time_constant_s = cfg.fusion.bias_time_constant_s;
    p.heading_fusion.estimate_scale = cfg.fusion.gyro_scale_time_constant_s > 0;
    if (p.heading_fusion.estimate_scale)
        p.heading_fusion.scale.time_constant_s = cfg.fusion.gyro_scale_time_constant_s;
}

// scheduler.* and the camera's rate: the loops' periods, priorities, CPUs.
void set_loop_params(const Config& cfg, PipelineParams& p) {
    p.loops.imu_period = hal::kNsPerSec / cfg.scheduler.imu_rate_hz;
    set_frame_rate(p, cfg.camera.fps);
    p.loops.integrator_period =
        static_cast<hal::TimeNs>(cfg.scheduler.integrator_period_ms) * hal::kNsPerMs;
    p.loops.imu_priority = cfg.scheduler.imu_priority;
    p.loops.frame_priority = cfg.scheduler.frame_priority;
    p.loops.integrator_priority = cfg.scheduler.integrator_priority;
    p.loops.output_priority = cfg.scheduler.telemetry_priority;
    p.loops.imu_cpu = cfg.scheduler.imu_cpu;
    p.loops.frame_cpu = cfg.scheduler.frame_cpu;
}

}  // namespace

PipelineParams pipeline_params(const Config& cfg, const CameraGeometry& camera, int width,
                               int height, bool use_imu) {
    PipelineParams p;
    p.width = width;
    p.height = height;
    set_vo_params(cfg, camera, p.vo);
    p.rotation_gate_dps = cfg.vo.rotation_gate_dps;
    p.vignetting_exponent = cfg.camera.vignetting_exponent;
    p.jpeg_fast_idct = cfg.camera.jpeg_fast_idct;
    set_fusion_params(cfg, use_imu, p);
    p.map_node_spacing_m = 1e-3 * cfg.map.node_spacing_mm;
    set_loop_params(cfg, p);
    return p;
}

drivers::DriveParams drive_params(const Config& cfg) {
    const auto& c = cfg.motors;
    drivers::DriveParams p;
    p.wheel_base_m = c.wheel_base_m;
    p.max_wheel_speed_mps = c.max_wheel_speed_mps;
    p.max_speed_mps = c.max_speed_mps;
    p.max_turn_rate_rps = c.max_turn_rate_dps * M_PI / 180.0;
    p.accel_mps2 = c.accel_mps2;
    p.angular_accel_rps2 = c.angular_accel_dps2 * M_PI / 180.0;
    p.motion_fraction = c.motion_fraction;
    p.min_duty = c.min_duty;
    p.deadman = static_cast<hal::TimeNs>(c.deadman_ms) * hal::kNsPerMs;
    return p;
}

RobotParams robot_params(const Config& cfg, const CameraGeometry& camera, int width, int height) {
    RobotParams rp;
    rp.pipeline = pipeline_params(cfg, camera, width, height, true);
    parse_stream_format(cfg.telemetry.udp_format, rp.telemetry.udp_format);
    parse_stream_format(cfg.telemetry.serial_format, rp.telemetry.serial_format);
    rp.telemetry.sysid = static_cast<uint8_t>(cfg.telemetry.system_id);
    rp.telemetry.max_patches = cfg.vo.max_patches;
    rp.telemetry_rate_hz = cfg.scheduler.telemetry_rate_hz;
    rp.max_speed_mps = cfg.motors.max_speed_mps;
    rp.max_turn_rate_rps = cfg.motors.max_turn_rate_dps * M_PI / 180.0;
    return rp;
}

}  // namespace suelo
