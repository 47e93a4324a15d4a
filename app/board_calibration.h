// The camera from a printed checkerboard lying on the floor (suelo calibrate
// --squares NxM --square-mm S), with OpenCV's calibration: corners found
// (findChessboardCorners) and refined (cornerSubPix) in every frame with
// the whole board in view, then calibrateCamera over those views for the
// principal point and the radial distortion (k1, k2), and each view's pose
// of the board for the camera's height and tilt.
//
// What a board lying flat cannot separate: all views see the same plane at
// the same height, so the image scale is f / h and nothing tells f from h
// (a longer lens higher up gives the same frames). The focal length is
// therefore held at the nominal one (the lens's, from sensor.yaml or the
// configuration) and the height is fitted: height / focal length, the
// metres per pixel the odometry needs, comes out right whatever the true
// focal length is; the tilt then scales with the focal length's error
// (3 % off: 1.5 deg read as 1.455). The aspect ratio fy / fx is fitted
// first, on up to 30 views with the focal length free; then fx and fy are
// held at the nominal mean with that aspect. Tangential distortion and k3
// are held at 0.
//
// Host only: OpenCV is linked into the host build, never into the robot's
// static ARM binary (README, Calibration).
#pragma once

#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "base/camera_model.h"

namespace suelo {

struct BoardSpec {
    int cols = 8, rows = 6;  // squares (the inner corners are one fewer each way)
    double square_mm = 4.0;
};

struct GreyFrame {
    const uint8_t* pixels = nullptr;  // width x height, stride = width
};

struct BoardCalibration {
    CameraGeometry camera;  // the nominal one with fx : fy, cx, cy, k1, k2 and the height fitted
    double height_m = 0, height_sd = 0;
    double pitch_deg = 0, pitch_sd = 0;  // camera.mount_pitch_deg / mount_roll_deg
    double roll_deg = 0, roll_sd = 0;
    double rms_px = 0;  // calibrateCamera's reprojection error
    int frames = 0;     // frames searched
    int views = 0;      // of them with the whole board found
};

// False with `why` (what to record instead): no board in view, a board of
// another size than `board` says, too few views of it.
bool calibrate_board(const std::vector<GreyFrame>& frames, int width, int height,
                     const BoardSpec& board, const CameraGeometry& nominal, BoardCalibration& out,
                     std::string& why);

// The board to print, as SVG at its true size (mm), its size written on it.
std::string board_svg(const BoardSpec& board);

// "NxM" squares: false when it is not two whole numbers 3..40. Inline: the
// ARM build, without OpenCV, parses the option to refuse it.
inline bool parse_squares(const char* text, BoardSpec& board) {
    char* end = nullptr;
    const long c = std::strtol(text, &end, 10);
    if (end == text || (*end != 'x' && *end != 'X')) return false;
    const char* rest = end + 1;
    const long r = std::strtol(rest, &end, 10);
    if (end == rest || *end != '\0' || c < 3 || c > 40 || r < 3 || r > 40) return false;
    board.cols = static_cast<int>(c);
    board.rows = static_cast<int>(r);
    return true;
}

}  // namespace suelo
