#include "firmware/pipeline/pipeline.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "base/log.h"
#include "drivers/image_file.h"

namespace suelo {

bool write_tum_line(FILE* f, const fusion::PoseSample& p) {
    const double v[7] = {p.x, p.y, p.z, p.qx, p.qy, p.qz, p.qw};
    for (double x : v)
        if (!std::isfinite(x)) return false;  // a NaN in a TUM file breaks every reader
    std::fprintf(f, "%.9f %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n", 1e-9 * static_cast<double>(p.t),
                 p.x, p.y, p.z, p.qx, p.qy, p.qz, p.qw);
    return true;
}

bool write_map_tum_line(FILE* f, const fusion::PoseSample& p) {
    if (!p.mapped || !std::isfinite(p.map_x) || !std::isfinite(p.map_y) ||
        !std::isfinite(p.map_yaw))
        return false;
    std::fprintf(f, "%.9f %.9f %.9f 0 0 0 %.9f %.9f\n", 1e-9 * static_cast<double>(p.t), p.map_x,
                 p.map_y, std::sin(p.map_yaw / 2), std::cos(p.map_yaw / 2));
    return true;
}

const char* calibration_state_name(CalibrationState s) {
    switch (s) {
        case CalibrationState::kNoImu:
            return "no-imu";
        case CalibrationState::kCollecting:
            return "collecting";
        case CalibrationState::kRefused:
            return "refused-moving";
        case CalibrationState::kDone:
            break;
    }
    return "done";
}

Pipeline::Pipeline(const PipelineParams& params, hal::Clock& clock, hal::Clock& wall,
                   hal::Camera& camera, hal::ImuSource* imu, PoseSink& sink)
    : params_(params),
      clock_(clock),
      wall_(wall),
      camera_(camera),
      imu_(params.use_imu ? imu : nullptr),
      sink_(sink),
      decoder_(params.width, params.height, params.jpeg_fast_idct),
      png_(params.width, params.height),
      flat_(params.vo.camera, params.width, params.height, params.vignetting_exponent),
      vo_(params.vo, params.width, params.height),
      gyro_(params.calibration_samples, params.tilt_time_constant_s),
      heading_(params.heading_fusion),
      ahrs_(params.ahrs),
      thesis_(params.thesis, params.calibration_samples) {
    step_params_.heading = params.heading;
    step_params_.tilt_compensation = params.tilt_compensation;
    step_params_.camera_height_m = params.vo.camera.height_m;
    step_params_.rotation_gate = params.vo.model == vo::MotionModel::kMean;
    step_params_.rotation_gate_dps = params.rotation_gate_dps;
}

void Pipeline::set_map(MapSink* map) {
    map_ = map;
    if (map_ && !floor_sampler_.ok())
        floor_sampler_ = map::FloorSampler(params_.vo.camera, params_.width, params_.height);
    if (map_ && !floor_sampler_.ok())
        LOG_WARN("map", "the floor map gets no samples: the camera sees too little floor");
}

void Pipeline::add_loops(Scheduler& sched) {
    const PipelineParams::Loops& l = params_.loops;
    LoopSpec imu;
    imu.name = "imu";
    imu.period = l.imu_period;
    imu.fifo_priority = l.imu_priority;
    imu.cpu = l.imu_cpu;
    sched.add(imu, imu_task_);
    LoopSpec frame;
    frame.name = "frame";
    frame.kind = LoopKind::kEvent;
    frame.period = params_.frame_interval;
    frame.fifo_priority = l.frame_priority;
    frame.cpu = l.frame_cpu;
    sched.add(frame, frame_task_);
    LoopSpec tick;
    tick.name = "integrator";
    tick.period = l.integrator_period;
    tick.fifo_priority = l.integrator_priority;
    sched.add(tick, tick_task_);
    if (!params_.output_loop) return;
    LoopSpec out;
    out.name = "output";
    out.period = 50 * hal::kNsPerMs;
    out.fifo_priority = l.output_priority;
    sched.add(out, output_task_);
}

// The gyro integrator and the AHRS advance here, at the IMU's rate, so a
// camera outage of any length loses no sample and no turn; the frame loop
// reads the states they leave in state_ring_.
bool Pipeline::ImuTask::run(hal::TimeNs) {
    if (!p_.imu_) return true;
    hal::MagSample m;
    bool have_mag = false;
    while (p_.imu_->poll_mag(m) > 0) {
        m.t -= p_.params_.imu_time_offset;  // into the camera's time
        p_.mag_ring_.push(m);               // the thesis's chain on the integrator tick
        have_mag = true;                    // the AHRS takes the newest with the next sample
    }
    hal::ImuSample s;
    while (p_.imu_->poll(s) > 0) {  // a full ring counts the drop
        s.t -= p_.params_.imu_time_offset;
        p_.tick_imu_ring_.push(s);
        p_.advance_imu(s, have_mag ? &m : nullptr);
        have_mag = false;
    }
    p_.publish_imu_health();
    return true;
}

bool Pipeline::TickTask::run(hal::TimeNs deadline) {
    hal::ImuSample s;
    while (p_.tick_imu_ring_.pop(s))
        p_.thesis_.add_imu(s);
    hal::MagSample m;
    while (p_.mag_ring_.pop(m))
        p_.thesis_.add_mag(m);
    p_.thesis_.tick(deadline);
    if (p_.thesis_.started()) p_.attitude_ring_.push(p_.thesis_.attitude());
    return true;
}

bool Pipeline::FrameTask::release_held(hal::TimeNs wait) {
    if (!holding_) return true;
    const hal::TimeNs due = held_.timestamp + p_.params_.imu_time_offset;
    if (p_.clock_.now() < due && wait > 0) {  // threads: sleep towards it (inline: never)
        const hal::TimeNs until = p_.clock_.now() + wait;
        p_.clock_.sleep_until(due < until ? due : until);
    }
    if (p_.clock_.now() < due) return false;
    p_.take_inertial_states();
    holding_ = false;
    p_.process_frame(held_);
    return true;
}

bool Pipeline::FrameTask::run(hal::TimeNs wait) {
    p_.take_inertial_states();
    if (!release_held(wait)) return true;  // a frame is waiting for its IMU samples
    bool any = false;
    for (;;) {
        hal::Frame f;
        const int r = p_.camera_.dequeue(f, any ? 0 : wait);
        if (r == -EAGAIN) break;
        if (!any) got_frame_at_ = p_.clock_.now();
        if (r == -ENODATA) {
            p_.finished_.store(true);
            break;
        }
        any = true;
        if (r < 0) {
            p_.skipped_.fetch_add(1, std::memory_order_relaxed);
            std::snprintf(p_.skip_reason_, sizeof p_.skip_reason_, "camera: %s (%s)",
                          std::strerror(-r), p_.camera_.last_error());
            LOG_WARN_RL("frame", "frame skipped: %s", p_.skip_reason_);
            continue;
        }
        if (p_.imu_ && p_.params_.imu_time_offset > 0 &&
            p_.clock_.now() < f.timestamp + p_.params_.imu_time_offset) {
            held_ = f;  // one buffer held: the camera has others
            holding_ = true;
            break;
        }
        p_.process_frame(f);  // gives the buffer back once decoded
    }
    if (!any) p_.bridge_outage();
    return any;
}

bool Pipeline::OutputTask::run(hal::TimeNs) {
    fusion::PoseSample s;
    while (p_.pose_ring_.pop(s))
        p_.sink_.write(s);
    return true;
}

void Pipeline::flush() {
    fusion::PoseSample s;
    while (pose_ring_.pop(s))
        sink_.write(s);
}

bool Pipeline::raw_frame_ok(const hal::Frame& f, int bytes_per_pixel) const {
    return f.width == params_.width && f.height == params_.height &&
           f.stride >= static_cast<uint32_t>(params_.width * bytes_per_pixel) &&
           f.bytes >= static_cast<size_t>(f.stride) * (f.height - 1) +
                          static_cast<size_t>(params_.width * bytes_per_pixel);
}

// One IMU sample into the integrator, then the attitude: the quaternion
// AHRS, started once the gyro is calibrated, with the magnetometer's newest
// reading when one came in; the state goes to the frame loop.
void Pipeline::advance_imu(const hal::ImuSample& s, const hal::MagSample* mag) {
    gyro_.add(s.t, s.gyro, s.accel_valid ? s.accel : nullptr);
    imu_samples_.fetch_add(1, std::memory_order_relaxed);
    if (!gyro_.calibrated() || gyro_.last_time() != s.t) return;  // collecting, or out of order
    double corrected[3];
    for (int i = 0; i < 3; ++i)
        corrected[i] = s.accel[i] - gyro_.accel_offset()[i];
    const double* acc = s.accel_valid ? corrected : nullptr;
    if (acc && last_ahrs_t_ != 0) accel_velocity_ += corrected[0] * 1e-9 * (s.t - last_ahrs_t_);
    const double* field = mag ? mag->field : nullptr;
    if (!ahrs_.initialized()) {
        if (acc) ahrs_.init(acc, field, gyro_.bias());
    } else {
        ahrs_.update(1e-9 * static_cast<double>(s.t - last_ahrs_t_), s.gyro, acc, field,
                     gyro_.still());
    }
    last_ahrs_t_ = s.t;
    InertialState st;
    st.t = s.t;
    st.angles = gyro_.angles();
    st.tilt = ahrs_.initialized();
    st.roll = ahrs_.roll();
    st.pitch = ahrs_.pitch();
    st.accel_velocity = accel_velocity_;
    state_ring_.push(st);  // a full ring counts the drop (imu_dropped)
}

void Pipeline::publish_imu_health() {
    mag_used_.store(ahrs_.mag_used(), std::memory_order_relaxed);
    mag_rejected_.store(ahrs_.mag_rejected(), std::memory_order_relaxed);
    calibration_.store(gyro_.calibrated()                 ? CalibrationState::kDone
                       : gyro_.calibration_refusals() > 0 ? CalibrationState::kRefused
                                                          : CalibrationState::kCollecting,
                       std::memory_order_relaxed);
    if (gyro_.calibration_refusals() != refusals_seen_) {
        refusals_seen_ = gyro_.calibration_refusals();
        LOG_WARN_RL("imu", "calibration refused, the robot is moving (%s): keep it still",
                    gyro_.last_refusal());
    }
}

// Frame loop: the IMU loop's states since the last call, into the history
// frames are read against. Called whether a frame came or not.
void Pipeline::take_inertial_states() {
    InertialState st;
    while (state_ring_.pop(st)) {
        frame_angles_.push(st.t, st.angles);
        newest_state_ = st;
    }
}

// A camera outage: no frame for outage_frames intervals. The stream keeps
// going with the last frame's pose turned by the gyro since (position held:
// nothing measures it), flagged gyro-only, every bridge_period.
void Pipeline::bridge_outage() {
    if (!have_prev_frame_ || !have_prev_yaw_ || frame_angles_.empty()) return;
    if (params_.heading != HeadingSource::kFused && params_.heading != HeadingSource::kFiltered &&
        params_.heading != HeadingSource::kGyro)
        return;
    const hal::TimeNs t = frame_angles_.newest_time();
    const hal::TimeNs since = t - pose_.pose().t;
    if (since < params_.outage_frames * params_.frame_interval) return;
    if (last_bridge_t_ > pose_.pose().t && t - last_bridge_t_ < params_.bridge_period) return;
    fusion::BodyAngles a;
    frame_angles_.at(t, a);
    const double raw = a.z - prev_angles_.z;
    const double dyaw = params_.heading == HeadingSource::kGyro
                            ? raw
                            : heading_.bridge(1e-9 * static_cast<double>(since), raw);
    if (pose_ring_.push(pose_.turned(t, dyaw))) gyro_only_.fetch_add(1, std::memory_order_relaxed);
    last_bridge_t_ = t;
}

void Pipeline::count_outage(hal::TimeNs frame_t) {
    if (!have_prev_frame_) {
        first_frame_t_ = frame_t;
        return;
    }
    const hal::TimeNs gap = frame_t - pose_.pose().t;
    if (gap < params_.outage_frames * params_.frame_interval) return;
    outages_.fetch_add(1, std::memory_order_relaxed);
    if (gap > longest_outage_ns_.load(std::memory_order_relaxed)) {
        longest_outage_ns_.store(gap, std::memory_order_relaxed);
        longest_outage_at_ns_.store(pose_.pose().t - first_frame_t_, std::memory_order_relaxed);
    }
}

// The frame as grey pixels into `grey` (params_.width x height, packed): 0,
// or a negative errno with `why` set.
int Pipeline::decode_frame(const hal::Frame& f, uint8_t* grey, const char*& why) {
    const bool image_file = f.format == hal::PixelFormat::kImageFile;
    const bool png =
        image_file && drivers::image_file_kind(f.data, f.bytes) == drivers::ImageFileKind::kPng;
    if (f.format == hal::PixelFormat::kMjpeg || (image_file && !png)) {
        const int r = decoder_.decode(f.data, f.bytes, grey);
        why = decoder_.last_error();
        return r;
    }
    if (png) {
        const int r = png_.decode(f.data, f.bytes, grey);
        why = png_.last_error();
        return r;
    }
    why = "unsupported pixel format";
    if (f.format == hal::PixelFormat::kGrey8 && raw_frame_ok(f, 1)) {
        for (int y = 0; y < params_.height; ++y)
            std::memcpy(grey + static_cast<size_t>(y) * params_.width,
                        f.data + static_cast<size_t>(y) * f.stride, params_.width);
        return 0;
    }
    if (f.format == hal::PixelFormat::kYuyv && raw_frame_ok(f, 2)) {
        for (int y = 0; y < params_.height; ++y) {  // Y0 U Y1 V: the luma is every other byte
            const uint8_t* src = f.data + static_cast<size_t>(y) * f.stride;
            uint8_t* dst = grey + static_cast<size_t>(y) * params_.width;
            for (int x = 0; x < params_.width; ++x)
                dst[x] = src[2 * x];
        }
        return 0;
    }
    why = "wrong size, short payload or unsupported pixel format";
    return -EINVAL;
}

void Pipeline::skip_undecodable(const hal::Frame& f, const char* why) {
    skipped_.fetch_add(1, std::memory_order_relaxed);
    decode_failures_.fetch_add(1, std::memory_order_relaxed);
    std::snprintf(skip_reason_, sizeof skip_reason_, "frame %u: %s", f.sequence, why);
    SkippedFrame sk;
    sk.sequence = f.sequence;
    std::snprintf(sk.why, sizeof sk.why, "%.*s", static_cast<int>(sizeof sk.why - 1), why);
    skipped_ring_.push(sk);
    LOG_WARN_RL("frame", "frame %u skipped: %s", f.sequence, why);
}

// VO on the decoded frame, then the pose: the increment from vision and the
// IMU (fusion/frame_step.h) composed onto the planar pose.
void Pipeline::track_and_compose(const hal::Frame& f, const vo::ImageView& grey) {
    fusion::Attitude att;
    while (attitude_ring_.pop(att)) {
        thesis_att_ = att;
        have_thesis_ = true;
    }
    fusion::BodyAngles angles;
    const bool have_gyro = imu_ && frame_angles_.at(f.timestamp, angles);
    fusion::InertialStep in;
    in.have_angles = have_gyro && have_prev_yaw_;
    in.gyro_dyaw = in.have_angles ? angles.z - prev_angles_.z : NAN;
    // The time since the previous frame scales VO's motion model over a gap
    // (a camera stall): VO searches the predicted shift, or stands it in.
    in.dt = have_prev_frame_ ? 1e-9 * static_cast<double>(f.timestamp - pose_.pose().t) : NAN;
    count_outage(f.timestamp);
    const vo::FrameMotion m = vo_.process(grey, in.gyro_dyaw, in.dt);
    frames_.fetch_add(1, std::memory_order_relaxed);
    masked_cells_.store(vo_.fixed_pattern().flagged(), std::memory_order_relaxed);

    if (have_prev_frame_) {
        in.angles = angles;
        in.prev_angles = prev_angles_;
        in.have_thesis = have_thesis_;
        in.thesis_yaw = thesis_att_.yaw;
        in.prev_thesis_yaw = prev_thesis_yaw_;
        fusion::VisionStep v;
        v.dx = m.dx;
        v.dy = m.dy;
        v.dyaw = m.dyaw;
        v.valid = m.valid;
        v.predicted = m.predicted;
        v.after_gap = m.after_gap;
        v.gap_supported = m.gap_supported;
        v.key_yaw = m.key_yaw;
        v.key_yaw_var = m.info[2][2] > 0 ? 1.0 / m.info[2][2] : 0.0;
        v.keyframe = m.keyframe;
        const fusion::FrameStep step = fusion::frame_step(step_params_, heading_, v, in);
        gyro_scale_ppm_.store(static_cast<int>(std::lround(1e6 * heading_.gyro_scale())),
                              std::memory_order_relaxed);
        if (m.predicted)
            predicted_.fetch_add(1, std::memory_order_relaxed);
        else if (!m.valid)
            invalid_.fetch_add(1, std::memory_order_relaxed);
        if (step.gated) gated_.fetch_add(1, std::memory_order_relaxed);
        const uint8_t flags = pose_flags(m);
        if (flags & fusion::kPoseAfterGap) after_gap_.fetch_add(1, std::memory_order_relaxed);
        if (flags & fusion::kPoseLowTexture) low_texture_.fetch_add(1, std::memory_order_relaxed);
        if (flags & fusion::kPoseLightStep) light_steps_.fetch_add(1, std::memory_order_relaxed);
        pose_.apply(f.timestamp, step.dx, step.dy, step.dyaw, m.inliers, m.valid, flags);
        check_scale(f, m, step.dx);
    } else {
        pose_.start(f.timestamp);
    }
    have_prev_frame_ = true;
    prev_thesis_yaw_ = thesis_att_.yaw;
    if (have_gyro) {
        prev_angles_ = angles;
        have_prev_yaw_ = true;
    }
}

// The camera height against the accelerometer (measured frames only):
// reported once when it turns out off, never applied.
void Pipeline::check_scale(const hal::Frame& f, const vo::FrameMotion& m, double dx) {
    if (!imu_ || !m.valid || m.predicted || m.after_gap || !gyro_.calibrated()) return;
    const bool was_off = scale_check_.off();
    scale_check_.add(1e-9 * static_cast<double>(f.timestamp), dx, newest_state_.accel_velocity);
    scale_check_ppm_.store(static_cast<int>(std::lround(1e6 * (scale_check_.ratio() - 1.0))),
                           std::memory_order_relaxed);
    scale_judged_.store(scale_check_.judged(), std::memory_order_relaxed);
    scale_off_.store(scale_check_.off(), std::memory_order_relaxed);
    if (scale_check_.off() && !was_off)
        LOG_WARN_RL("vo",
                    "the accelerometer says vision's distances are %+.1f %% (+-%.1f) off: "
                    "camera.height_above_floor_m (%.4f m) looks wrong; suelo calibrate --distance",
                    100 * (scale_check_.ratio() - 1.0), 100 * scale_check_.sd(),
                    params_.vo.camera.height_m);
}

uint8_t Pipeline::pose_flags(const vo::FrameMotion& m) const {
    uint8_t flags = 0;
    if (m.predicted) flags |= fusion::kPosePredicted;
    if (!m.valid && !m.predicted) flags |= fusion::kPoseLost;
    if (m.valid && m.after_gap) flags |= fusion::kPoseAfterGap;
    if (m.valid && m.inliers < params_.low_texture_inliers) flags |= fusion::kPoseLowTexture;
    if (m.valid && m.light_step) flags |= fusion::kPoseLightStep;
    return flags;
}

void Pipeline::process_frame(const hal::Frame& f) {
    take_inertial_states();  // those the IMU loop left while the frame was dequeued
    const hal::TimeNs t0 = wall_.now();
    // Straight into VO's next frame buffer: no copy between decode and VO.
    uint8_t* grey = vo_.next_frame_buffer();
    const char* why = "";
    const int r = decode_frame(f, grey, why);
    // The driver's buffer is free once decoded: back to the queue before VO.
    if (const int rq = camera_.requeue(f); rq < 0)
        LOG_WARN_RL("frame", "frame %u: requeue failed: %s (%s)", f.sequence, std::strerror(-rq),
                    camera_.last_error());
    if (r == 0) flat_.apply(grey);
    const hal::TimeNs t1 = wall_.now();
    decode_ns_.fetch_add(t1 - t0, std::memory_order_relaxed);
    if (r < 0) {
        skip_undecodable(f, why);
        return;
    }
    const vo::ImageView view{grey, params_.width, params_.height, params_.width};
    track_and_compose(f, view);
    vo_ns_.fetch_add(wall_.now() - t1, std::memory_order_relaxed);
    // Roll and pitch of the output attitude from the AHRS (absolute, against
    // gravity); the frame-to-frame tilt changes above come from the gyro
    // integrator, which interpolates to the exposure time.
    if (newest_state_.tilt) pose_.set_tilt(newest_state_.roll, newest_state_.pitch);
    fusion::PoseSample out = pose_.pose();
    if (map_) feed_map(view, out);
    pose_ring_.push(out);
}

// The floor map: a floor sample when the pose has moved a node's spacing
// since the last (measured poses only), and the newest correction applied.
void Pipeline::feed_map(const vo::ImageView& grey, fusion::PoseSample& out) {
    const Se2 odom{out.x, out.y, out.yaw};
    const Se2 moved = between(last_fed_, odom);
    const bool due = !fed_map_ || std::hypot(moved.x, moved.y) >= params_.map_node_spacing_m ||
                     std::fabs(moved.yaw) >= params_.map_node_yaw_deg * M_PI / 180;
    if (due && out.valid_increment && floor_sampler_.ok() &&
        !(out.flags & (fusion::kPoseLost | fusion::kPosePredicted | fusion::kPoseAfterGap))) {
        const hal::TimeNs t0 = wall_.now();
        map_frame_.t_ns = out.t;
        map_frame_.odom = odom;
        map_frame_.cells = floor_sampler_.grid().cells;
        floor_sampler_.sample(grey, map_frame_.pixels, &vo_.fixed_pattern());
        map_ns_.fetch_add(wall_.now() - t0, std::memory_order_relaxed);
        (map_->floor(map_frame_) ? map_fed_ : map_dropped_).fetch_add(1, std::memory_order_relaxed);
        last_fed_ = odom;
        fed_map_ = true;
    }
    if (map_->correction(map_correction_)) have_map_correction_ = true;
    if (!have_map_correction_ || !map_correction_.localized) return;
    const Se2 m = compose(map_correction_.map_from_odom, odom);
    out.mapped = true;
    out.map_x = m.x;
    out.map_y = m.y;
    out.map_yaw = m.yaw;
    out.map_resets = map_correction_.resets;
}

PipelineStats Pipeline::stats() const {
    PipelineStats s;
    s.frames = frames_.load();
    s.skipped = skipped_.load();
    s.decode_failures = decode_failures_.load();
    s.invalid_motion = invalid_.load();
    s.predicted = predicted_.load();
    s.gated = gated_.load();
    s.after_gap = after_gap_.load();
    s.low_texture = low_texture_.load();
    s.light_steps = light_steps_.load();
    s.masked_cells = masked_cells_.load();
    s.gyro_scale_ppm = gyro_scale_ppm_.load();
    s.scale_check_ppm = scale_check_ppm_.load();
    s.scale_judged = scale_judged_.load();
    s.scale_off = scale_off_.load();
    s.map_fed = map_fed_.load();
    s.map_dropped = map_dropped_.load();
    s.map_ns = map_ns_.load();
    s.imu_samples = imu_samples_.load();
    s.mag_used = mag_used_.load();
    s.mag_rejected = mag_rejected_.load();
    s.imu_dropped = state_ring_.dropped();
    s.outages = outages_.load();
    s.longest_outage_s = 1e-9 * static_cast<double>(longest_outage_ns_.load());
    s.longest_outage_at_s = 1e-9 * static_cast<double>(longest_outage_at_ns_.load());
    s.gyro_only_poses = gyro_only_.load();
    s.pose_dropped = pose_ring_.dropped();
    s.decode_ns = decode_ns_.load();
    s.vo_ns = vo_ns_.load();
    s.calibration = calibration();
    return s;
}

}  // namespace suelo
