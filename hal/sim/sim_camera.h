// The simulated downward camera: renders the floor under the robot's pose
// at each frame's exposure time through the configured camera model
// (intrinsics, lens distortion, mounting), with bilinear sampling of the
// floor raster, vignetting, motion blur over the exposure, a slowly
// drifting exposure, sensor noise, and MJPEG encoding (libjpeg-turbo) as
// the UVC camera sends it, or raw GREY. Frames come at `fps` on the clock
// it is given, so it runs as fast as the simulated clock moves.
#pragma once

#include <cstdint>
#include <vector>

#include "base/camera_model.h"
#include "hal/camera.h"
#include "hal/sim/floor_texture.h"
#include "hal/sim/sim_world.h"

namespace suelo::sim {

struct CameraParams {
    int width = 640, height = 480;
    double fps = 90.0;
    CameraGeometry geometry;
    double exposure_s = 0.002;
    int max_blur_samples = 4;          // sub-frames over the exposure (1: no blur)
    double vignetting_exponent = 2.0;  // brightness (1 + |x_n|^2)^-k: cos^4 for k = 2
    double exposure_drift = 0.04;      // relative brightness change, slow sine...
    double exposure_period_s = 7.0;    // ...of this period
    double noise = 1.5;                // grey levels, RMS
    bool mjpeg = true;                 // else GREY
    int jpeg_quality = 90;
    uint32_t seed = 11;
    // Camera stalls: no frame for stall_s, every stall_every_s (0: none),
    // the first at stall_every_s (USB cameras stall for 0.15-0.3 s).
    double stall_every_s = 0.0;
    double stall_s = 0.25;
    // Real-floor conditions (all off by default):
    // the room light steps between 1 and light_step_gain (x) plus
    // light_step_offset (grey levels) every light_step_every_s (0: never);
    double light_step_every_s = 0.0;
    double light_step_gain = 1.0;
    double light_step_offset = 0.0;
    double light = 1.0;      // the room light: brightness factor
    double contrast = 1.0;   // floor texture contrast around mid-grey (the plastic table: 0.1-0.25)
    double drop_rate = 0.0;  // fraction of frames lost at random (seeded)
    // Image-fixed artefacts: an LED's specular reflection of `specular` grey
    // levels (Gaussian, sigma specular_px, at image point specular_x/y), the
    // chassis shadow darkening the bottom shadow_px rows to shadow (0..1).
    double specular = 0.0;
    double specular_x = 420.0, specular_y = 160.0, specular_px = 40.0;
    double shadow = 1.0;
    int shadow_px = 90;
    // Floor relief: bumps of +-relief_m, relief_wavelength_m apart (0: flat).
    double relief_m = 0.0;
    double relief_wavelength_m = 0.015;
};

// The true pose of one rendered frame.
struct FrameTruth {
    hal::TimeNs t;
    double x, y, yaw;
};

class SimCamera final : public hal::Camera {
  public:
    SimCamera(const CameraParams& p, SimWorld& world, const FloorRaster& floor, hal::Clock& clock,
              hal::TimeNs first_frame);
    ~SimCamera() override;
    SimCamera(const SimCamera&) = delete;
    SimCamera& operator=(const SimCamera&) = delete;

    int start() override;
    int stop() override;
    int dequeue(hal::Frame& out, hal::TimeNs timeout) override;
    int requeue(const hal::Frame&) override { return 0; }
    const char* last_error() const override { return error_; }

    // Frames rendered so far and their true poses (read after the loops stop).
    const std::vector<FrameTruth>& truth() const { return truth_; }
    uint64_t frames() const { return sequence_; }
    uint64_t stalled_frames() const { return stalled_; }  // frames a stall swallowed
    uint64_t dropped_frames() const { return dropped_; }  // frames drop_rate lost

  private:
    void render(hal::TimeNs t);
    bool in_stall(hal::TimeNs t) const;
    bool dropped();  // drop_rate's draw for the next frame
    void light_at(double t_s, float& gain, float& offset) const;
    // One sub-frame's floor, added to accum_: the view from s.
    void sample_floor(const BodyState& s);

    CameraParams p_;
    SimWorld& world_;
    const FloorRaster& floor_;
    FloorRelief relief_;
    hal::Clock& clock_;
    hal::TimeNs next_;
    hal::TimeNs first_;  // the first frame's time (stalls count from it)
    uint64_t stalled_ = 0;
    uint64_t dropped_ = 0;
    uint32_t drop_rng_ = 0x9e3779b9u;
    hal::TimeNs period_;
    bool started_ = false;
    uint32_t sequence_ = 0;
    std::vector<float> floor_x_, floor_y_, gain_;  // per pixel: body-frame floor point, vignetting
    std::vector<float> fixed_;  // per pixel: image-fixed light (specular), grey levels
    std::vector<float> accum_;
    std::vector<uint8_t> grey_;
    std::vector<uint8_t> jpeg_;
    void* tj_ = nullptr;
    uint32_t rng_;
    std::vector<FrameTruth> truth_;
    char error_[160] = "";
};

}  // namespace suelo::sim
