// The floor mosaic: frames of the downward camera stitched by their poses
// into one picture of the floor (`suelo mosaic`). Each mosaic pixel is a
// floor point; a frame is warped onto it by the inverse map, floor point ->
// body frame (the robot's SE(2) pose) -> image pixel (the camera model and
// its mounting, base/camera_model.h), sampled bilinearly after the
// vignetting correction. Before a frame is added its exposure is matched to
// what the mosaic already shows where they overlap (one gain per frame), and
// what still differs there, the overlap residual, says how well the poses
// fit: a few grey levels for true poses, the floor's contrast for wrong ones.
// Frames are blended by a feathered average (weights falling off towards
// the image border), so seams do not show.
//
// Pure computation: no I/O. Memory: 8 bytes per mosaic pixel (the weighted
// sum and the weight, float), plus one frame's samples (12 bytes each) and
// its corrected copy (4 bytes per frame pixel).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "base/camera_model.h"

namespace suelo::mosaic {

// The robot's pose on the floor: metres, radians; x forward and y left at
// the start, yaw counter-clockwise (as suelo's trajectories have it). Roll
// and pitch are the chassis' tilt (q = qz(yaw) qy(pitch) qx(roll), as in a
// TUM quaternion): a few tenths of a degree of pitch move the floor under a
// camera 5 cm up by a few pixels, so they are used when known.
struct RobotPose {
    double x = 0, y = 0, yaw = 0;
    double roll = 0, pitch = 0;
};

// Where the mosaic lies on the floor, seen from above the way the station
// and the SVG plots draw it: x up, y to the left. The centre of pixel
// (col, row) is the floor point x = top_x - (row + 0.5) m_per_px,
// y = left_y - (col + 0.5) m_per_px.
struct MosaicGrid {
    double top_x = 0, left_y = 0;  // m: the floor coordinate of the top and left edges
    double m_per_px = 0;
    int width = 0, height = 0;

    void to_pixel(double x, double y, double& col, double& row) const {
        col = (left_y - y) / m_per_px - 0.5;
        row = (top_x - x) / m_per_px - 0.5;
    }
    void to_floor(double col, double row, double& x, double& y) const {
        x = top_x - (row + 0.5) * m_per_px;
        y = left_y - (col + 0.5) * m_per_px;
    }
};

// An axis-aligned box of floor coordinates (m).
struct FloorBox {
    double min_x = 1e300, max_x = -1e300, min_y = 1e300, max_y = -1e300;
    bool empty() const { return min_x > max_x; }
    void add(double x, double y);
    void add(const FloorBox& b);
};

// The camera of a chassis tilted by roll and pitch (its mounting turned
// with it).
CameraGeometry tilted_camera(const CameraGeometry& cam, double roll, double pitch);

// The floor a frame sees from `pose`: the box around its border's floor
// points (8 along each side, so a distorted border is followed).
FloorBox frame_footprint(const CameraGeometry& cam, int width, int height, const RobotPose& pose);

// The grid of m_per_px pixels covering `box`.
MosaicGrid grid_covering(const FloorBox& box, double m_per_px);

// What adding one frame found.
struct FrameFit {
    double gain = 1;      // its exposure relative to the mosaic
    double residual = 0;  // mean |frame - mosaic| over the overlap, grey levels
    size_t overlap = 0;   // mosaic pixels it shares with the frames before
    size_t samples = 0;   // mosaic pixels it covers
};

class FloorMosaic {
  public:
    // flat_gain: the vignetting correction per frame pixel (width x height,
    // multiplied in), or empty for none.
    FloorMosaic(const MosaicGrid& grid, const CameraGeometry& cam, int frame_width,
                int frame_height, std::vector<float> flat_gain);

    // Adds a grey frame (stride = frame width) seen from `pose`.
    FrameFit add(const uint8_t* grey, const RobotPose& pose);

    const MosaicGrid& grid() const { return grid_; }
    // The blended grey level at a pixel; false where no frame saw it.
    bool value_at(int col, int row, float& value) const;
    // Mean |gradient| (grey levels per pixel, both axes summed) over the
    // covered pixels: a sharp mosaic has the floor's, a blurred one less.
    double mean_gradient() const;
    size_t memory_bytes() const;

  private:
    struct Sample {
        uint32_t index;  // mosaic pixel
        float value;     // the frame's corrected grey level there
        float weight;    // feathering
    };
    void correct(const uint8_t* grey);
    void warp(const RobotPose& pose);
    void warp_row(int row, int col0, int col1, const RobotPose& pose, const CameraGeometry& cam);
    double overlap_gain(size_t& overlap) const;
    double overlap_residual(double gain) const;
    void accumulate(double gain);
    float feather(double u, double v) const;

    MosaicGrid grid_;
    CameraGeometry cam_;
    int fw_, fh_;
    std::vector<float> flat_;
    std::vector<float> sum_, weight_;  // per mosaic pixel
    std::vector<float> frame_;         // the frame being added, corrected
    std::vector<Sample> samples_;      // its warped pixels
    double inv_ramp_ = 1.0;            // 1 / the feathering ramp's width, px
    double last_gain_ = 1.0;
};

// An 8-bit RGB image, rows top to bottom.
struct RgbImage {
    int width = 0, height = 0;
    std::vector<uint8_t> pixels;  // width * height * 3
};

struct Rgb {
    uint8_t r, g, b;
};

// The mosaic in grey, `background` where no frame saw the floor.
RgbImage render(const FloorMosaic& m, Rgb background);

// A path of floor points drawn as a line `width_px` wide (clipped to the
// image).
void draw_path(RgbImage& img, const MosaicGrid& grid, const std::vector<RobotPose>& path,
               Rgb colour, int width_px);

}  // namespace suelo::mosaic
