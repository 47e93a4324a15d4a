// The odometry pipeline as the scheduler runs it, the same on the robot,
// in replay and in the simulator:
//   IMU loop (periodic)   ImuSource -> gyro integrator + AHRS, at the IMU's
//                         own rate whatever the camera does -> state ring
//   frame loop (event)    Camera -> MJPEG decode -> VO (gyro yaw as the
//                         prediction hint) -> heading + pose -> pose ring;
//                         in a camera outage, the last pose turned by the
//                         gyro (flagged gyro-only) every bridge_period
//   output loop (periodic) pose ring -> PoseSink (trajectory file, telemetry)
// Loops talk only through the SPSC rings, so each may run on its own
// thread. Everything is allocated in the constructor.
#pragma once

#include <atomic>
#include <cstdint>
#include <cstdio>

#include "base/ring.h"
#include "drivers/mjpeg_decoder.h"
#include "drivers/png_decoder.h"
#include "firmware/pipeline/map_feed.h"
#include "firmware/runtime/scheduler.h"
#include "fusion/frame_step.h"
#include "fusion/gyro_integrator.h"
#include "fusion/heading_fusion.h"
#include "fusion/mahony_ahrs.h"
#include "fusion/planar_pose.h"
#include "fusion/scale_check.h"
#include "fusion/thesis_attitude.h"
#include "hal/camera.h"
#include "hal/imu_source.h"
#include "map/floor_image.h"
#include "vo/flat_field.h"
#include "vo/visual_odometry.h"

namespace suelo {

using fusion::HeadingSource;  // fusion/frame_step.h

struct PipelineParams {
    vo::VoParams vo;
    int width = 640, height = 480;
    HeadingSource heading = HeadingSource::kFused;
    fusion::HeadingFusionParams heading_fusion;
    fusion::ThesisParams thesis;
    fusion::AhrsParams ahrs;
    bool use_imu = true;  // false: vision only, IMU samples ignored
    int calibration_samples = 200;
    // The IMU's timestamps minus the camera's for the same instant
    // (imu.time_offset_ms): subtracted from every IMU sample; when positive,
    // a frame is held until the clock is this far past its exposure, so
    // the samples that cover it have come in.
    hal::TimeNs imu_time_offset = 0;
    double rotation_gate_dps = 3.0;  // mean model only (thesis Sec. 5.4)
    // Remove the floor shift that a tilt change of the chassis between two
    // frames causes (height * d_tilt), using the gyro's x and y rates.
    bool tilt_compensation = true;
    double vignetting_exponent = 2.0;  // vo/flat_field.h; 0 = off
    bool jpeg_fast_idct = false;       // drivers/mjpeg_decoder.h
    double tilt_time_constant_s = 1.0;
    // A measured frame with fewer inliers than this is flagged low texture.
    int low_texture_inliers = 12;
    // The loops' rates and real-time settings ([scheduler] in the config).
    struct Loops {
        hal::TimeNs imu_period = 10 * hal::kNsPerMs;
        hal::TimeNs integrator_period = 100 * hal::kNsPerMs;  // thesis Sec. 5.1
        int imu_priority = 80, frame_priority = 70, integrator_priority = 75;
        int output_priority = 0;
        int imu_cpu = -1, frame_cpu = -1;
    } loops;
    // The pipeline's own output loop (20 Hz) feeds the PoseSink; false when
    // the caller drains the poses itself with flush() (firmware/robot.h).
    bool output_loop = true;
    // The camera's frame interval (1 / camera.fps): the frame loop's
    // expected interval; a frame later than outage_frames of them starts an
    // outage, in which a gyro-only pose goes out every bridge_period.
    hal::TimeNs frame_interval = hal::kNsPerSec / 90;
    int outage_frames = 5;
    hal::TimeNs bridge_period = 50 * hal::kNsPerMs;
    // The floor map's feed (set_map): a floor sample every this much travel or turn.
    double map_node_spacing_m = 0.004;
    double map_node_yaw_deg = 5.0;
};

class PoseSink {
  public:
    virtual ~PoseSink() = default;
    virtual void write(const fusion::PoseSample& pose) = 0;
};

// One TUM line "t x y z qx qy qz qw" (s, m; 9 decimals), as every suelo
// trajectory file has it. A pose with a non-finite value is not written
// (returns false: the caller counts it).
bool write_tum_line(FILE* f, const fusion::PoseSample& p);
// The same for the pose's map estimate (planar: no tilt); false when the
// pose has none or it is not finite.
bool write_map_tum_line(FILE* f, const fusion::PoseSample& p);

enum class CalibrationState : uint8_t {
    kNoImu,       // vision only
    kCollecting,  // gyro bias / accel offset: keep the robot still
    kRefused,     // it moved during calibration: still trying
    kDone,
};
const char* calibration_state_name(CalibrationState s);

struct PipelineStats {
    uint64_t frames = 0;           // frames that went through VO
    uint64_t skipped = 0;          // unreadable or undecodable frames
    uint64_t decode_failures = 0;  // of which undecodable (corrupt MJPEG, wrong size)
    uint64_t invalid_motion = 0;   // frames whose motion could not be estimated
    uint64_t predicted = 0;    // frames the motion model gave the pose instead (a stall, lost view)
    uint64_t gated = 0;        // mean model: translation dropped while turning
    uint64_t after_gap = 0;    // measured across a gap in the frames (a stall)
    uint64_t low_texture = 0;  // measured with fewer than low_texture_inliers
    uint64_t light_steps = 0;  // measured across a light step
    int masked_cells = 0;      // image cells an image-fixed pattern keeps patches off (now)
    int gyro_scale_ppm = 0;    // the gyro's scale error learned against vision (now)
    // Vision's metres per accelerometer metre (fusion/scale_check.h), ppm
    // off 1, and whether that says the camera height is off (> 3 %).
    int scale_check_ppm = 0;
    bool scale_judged = false, scale_off = false;
    uint64_t map_fed = 0, map_dropped = 0;  // floor samples given to the map / dropped by it
    int64_t map_ns = 0;                     // wall time sampling the floor for it
    uint64_t imu_samples = 0;
    // Camera outages: frames later than PipelineParams::outage_frames
    // intervals, the longest (s) and when it began (s, stream time), and the
    // gyro-only poses sent meanwhile.
    uint64_t outages = 0;
    double longest_outage_s = 0, longest_outage_at_s = 0;
    uint64_t gyro_only_poses = 0;
    uint64_t mag_used = 0;      // AHRS: magnetometer readings trusted...
    uint64_t mag_rejected = 0;  // ...and ignored as disturbed
    uint64_t imu_dropped = 0;
    uint64_t pose_dropped = 0;
    int64_t decode_ns = 0;  // wall time in the decoder
    int64_t vo_ns = 0;      // wall time in VO + fusion
    CalibrationState calibration = CalibrationState::kCollecting;
};

// A frame the pipeline could not decode: its sequence number and why. The
// pipeline keeps the latest in a small ring for whoever can name them (the
// replay maps sequence numbers to files); on the robot nobody reads it and
// a full ring drops, so the frame path never waits or allocates.
struct SkippedFrame {
    uint32_t sequence = 0;
    char why[120] = "";
};

class Pipeline {
  public:
    Pipeline(const PipelineParams& params, hal::Clock& clock, hal::Clock& wall, hal::Camera& camera,
             hal::ImuSource* imu, PoseSink& sink);

    // Feeds the floor map (before the loops start; null: no map). The
    // sink must outlive the pipeline's loops.
    void set_map(MapSink* map);
    // Adds the three loops to a scheduler (before it starts).
    void add_loops(Scheduler& sched);
    // True once the camera reported the end of its stream.
    bool finished() const { return finished_.load(); }
    // Writes out whatever poses are in the ring: after the loops stop, or
    // from the caller's loop when output_loop is false (one consumer only).
    void flush();
    PipelineStats stats() const;
    CalibrationState calibration() const {
        return imu_ ? calibration_.load() : CalibrationState::kNoImu;
    }
    const drivers::MjpegDecoder& decoder() const { return decoder_; }
    const char* last_skip_reason() const { return skip_reason_; }
    // One consumer: the undecodable frames since the last call, oldest first.
    bool pop_skipped(SkippedFrame& out) { return skipped_ring_.pop(out); }
    uint64_t skipped_not_itemized() const { return skipped_ring_.dropped(); }

  private:
    // Why this frame's pose is less than a measured one (fusion::PoseFlag).
    uint8_t pose_flags(const vo::FrameMotion& m) const;
    struct ImuTask : LoopTask {
        explicit ImuTask(Pipeline& p) : p_(p) {}
        bool run(hal::TimeNs) override;
        Pipeline& p_;
    };
    struct FrameTask : LoopTask {
        explicit FrameTask(Pipeline& p) : p_(p) {}
        bool run(hal::TimeNs wait) override;
        hal::TimeNs event_time() const override { return got_frame_at_; }
        // The held frame, once the IMU samples covering it are due: true
        // when it was processed (or there was none).
        bool release_held(hal::TimeNs wait);
        Pipeline& p_;
        hal::TimeNs got_frame_at_ = 0;
        hal::Frame held_;
        bool holding_ = false;
    };
    struct TickTask : LoopTask {
        explicit TickTask(Pipeline& p) : p_(p) {}
        bool run(hal::TimeNs deadline) override;
        Pipeline& p_;
    };
    struct OutputTask : LoopTask {
        explicit OutputTask(Pipeline& p) : p_(p) {}
        bool run(hal::TimeNs) override;
        Pipeline& p_;
    };

    // The IMU's state the frame loop reads: angles, and the AHRS tilt.
    struct InertialState {
        hal::TimeNs t = 0;
        fusion::BodyAngles angles;
        bool tilt = false;  // roll and pitch valid (the AHRS has started)
        double roll = 0, pitch = 0;
        double accel_velocity = 0;  // forward specific force integrated, m/s
    };
    void advance_imu(const hal::ImuSample& s, const hal::MagSample* mag);
    void publish_imu_health();
    void take_inertial_states();
    void bridge_outage();
    void count_outage(hal::TimeNs frame_t);
    void process_frame(const hal::Frame& f);
    int decode_frame(const hal::Frame& f, uint8_t* grey, const char*& why);
    void skip_undecodable(const hal::Frame& f, const char* why);
    void track_and_compose(const hal::Frame& f, const vo::ImageView& grey);
    bool raw_frame_ok(const hal::Frame& f, int bytes_per_pixel) const;
    void feed_map(const vo::ImageView& grey, fusion::PoseSample& out);
    void check_scale(const hal::Frame& f, const vo::FrameMotion& m, double dx);

    PipelineParams params_;
    hal::Clock& clock_;
    hal::Clock& wall_;
    hal::Camera& camera_;
    hal::ImuSource* imu_;
    PoseSink& sink_;
    drivers::MjpegDecoder decoder_;
    drivers::PngDecoder png_;
    vo::FlatField flat_;
    vo::VisualOdometry vo_;
    fusion::GyroIntegrator gyro_;
    fusion::HeadingFusion heading_;
    fusion::FrameStepParams step_params_;
    fusion::PlanarPose pose_;
    SpscRing<hal::ImuSample, 2048> tick_imu_ring_;  // IMU loop -> integrator tick (2 kHz)
    SpscRing<hal::MagSample, 128> mag_ring_;
    // IMU loop -> frame loop, a state per sample: 41 s at 100 Hz, 0.4 s at
    // 10 kHz; the frame loop empties it whether frames come or not.
    SpscRing<InertialState, 4096> state_ring_;
    fusion::AngleHistory frame_angles_;  // the frame loop's copy, to read at exposure times
    InertialState newest_state_;
    fusion::MahonyAhrs ahrs_;
    hal::TimeNs last_ahrs_t_ = 0;
    std::atomic<uint64_t> mag_used_{0}, mag_rejected_{0};
    SpscRing<fusion::Attitude, 16> attitude_ring_;  // integrator tick -> frame loop
    fusion::ThesisAttitude thesis_;
    fusion::Attitude thesis_att_;
    double prev_thesis_yaw_ = 0.0;
    bool have_thesis_ = false;
    SpscRing<fusion::PoseSample, 1024> pose_ring_;
    ImuTask imu_task_{*this};
    FrameTask frame_task_{*this};
    TickTask tick_task_{*this};
    OutputTask output_task_{*this};
    std::atomic<bool> finished_{false};
    bool have_prev_frame_ = false;
    uint64_t refusals_seen_ = 0;
    bool have_prev_yaw_ = false;
    fusion::BodyAngles prev_angles_;
    hal::TimeNs last_bridge_t_ = 0;
    std::atomic<uint64_t> outages_{0}, gyro_only_{0};
    std::atomic<int64_t> longest_outage_ns_{0}, longest_outage_at_ns_{0};
    hal::TimeNs first_frame_t_ = 0;
    // Frame-loop counters (read by others through stats()).
    std::atomic<uint64_t> frames_{0}, skipped_{0}, invalid_{0}, gated_{0}, imu_samples_{0},
        predicted_{0}, after_gap_{0}, low_texture_{0}, light_steps_{0};
    std::atomic<int> masked_cells_{0};
    std::atomic<int> gyro_scale_ppm_{0};
    fusion::ScaleCheck scale_check_;
    double accel_velocity_ = 0;  // IMU loop's
    std::atomic<int> scale_check_ppm_{0};
    std::atomic<bool> scale_judged_{false}, scale_off_{false};
    std::atomic<uint64_t> decode_failures_{0};
    std::atomic<int64_t> decode_ns_{0}, vo_ns_{0};
    std::atomic<CalibrationState> calibration_{CalibrationState::kCollecting};
    char skip_reason_[256] = "";
    SpscRing<SkippedFrame, 128> skipped_ring_;
    // The floor map (frame loop only, but the counters).
    MapSink* map_ = nullptr;
    map::FloorSampler floor_sampler_;
    MapFrame map_frame_;
    MapCorrection map_correction_;
    bool have_map_correction_ = false, fed_map_ = false;
    Se2 last_fed_;
    std::atomic<uint64_t> map_fed_{0}, map_dropped_{0};
    std::atomic<int64_t> map_ns_{0};
};

}  // namespace suelo
