#include "app/board_calibration.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace suelo {
namespace {

constexpr int kMaxSearched = 240;  // frames searched for the board, evenly spread
constexpr int kMaxViews = 120;     // views calibrated on, evenly spread
constexpr int kMinViews = 10;
constexpr double kDeg = 180.0 / M_PI;

cv::Size inner(const BoardSpec& b) {
    return {b.cols - 1, b.rows - 1};
}

std::vector<cv::Point3f> board_points(const BoardSpec& b) {
    std::vector<cv::Point3f> p;
    const float s = static_cast<float>(b.square_mm * 1e-3);
    for (int j = 0; j < b.rows - 1; ++j)
        for (int i = 0; i < b.cols - 1; ++i)
            p.emplace_back(i * s, j * s, 0.0f);
    return p;
}

// The board's inner corners in `img`, refined to a fraction of a pixel.
bool find_corners(const cv::Mat& img, const BoardSpec& b, int window,
                  std::vector<cv::Point2f>& corners) {
    const int flags = cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE;
    if (!cv::findChessboardCorners(img, inner(b), corners, flags)) return false;
    cv::cornerSubPix(img, corners, {window, window}, {-1, -1},
                     {cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-4});
    return true;
}

// The squares of whatever checkerboard is in `img` (0 x 0: none).
cv::Size squares_in_view(const cv::Mat& img) {
    std::vector<cv::Point2f> corners;
    cv::Mat meta;
    if (!cv::findChessboardCornersSB(img, {3, 3}, corners, cv::CALIB_CB_LARGER, meta) ||
        meta.empty())
        return {0, 0};
    return {meta.cols + 1, meta.rows + 1};
}

std::string size_text(cv::Size s) {
    return std::to_string(s.width) + "x" + std::to_string(s.height);
}

// `seen` is in whichever orientation the board lay: turned to the way the
// user counts (the longer side first when they gave it first).
std::string wrong_size(cv::Size seen, const BoardSpec& b) {
    if ((seen.width > seen.height) != (b.cols > b.rows) && b.cols != b.rows)
        std::swap(seen.width, seen.height);
    return "the board in view has " + size_text(seen) + " squares, not " +
           size_text({b.cols, b.rows}) + ": give --squares " + size_text(seen) +
           " or print the board that suelo calibrate --board-svg writes";
}

// Why no frame showed the board: one of another size, or none at all.
std::string why_not_found(const std::vector<GreyFrame>& frames, int w, int h, const BoardSpec& b) {
    for (size_t k = 0; k < frames.size(); k += std::max<size_t>(1, frames.size() / 8)) {
        const cv::Mat img(h, w, CV_8UC1, const_cast<uint8_t*>(frames[k].pixels));
        const cv::Size seen = squares_in_view(img);
        if (seen.width > 0) return wrong_size(seen, b);
    }
    return "no board in view in any of " + std::to_string(frames.size()) +
           " frames: put the printed board flat on the floor under the camera, lit evenly, and "
           "record the robot driving over it and turning in place on it with the whole board "
           "in the image";
}

struct Views {
    std::vector<std::vector<cv::Point3f>> object;
    std::vector<std::vector<cv::Point2f>> image;
    cv::Mat first;  // the first frame the board was found in
};

void search(const std::vector<GreyFrame>& frames, int w, int h, const BoardSpec& b, int window,
            Views& v, int& searched) {
    const size_t step = std::max<size_t>(1, frames.size() / kMaxSearched);
    const std::vector<cv::Point3f> obj = board_points(b);
    searched = 0;
    for (size_t k = 0; k < frames.size(); k += step, ++searched) {
        const cv::Mat img(h, w, CV_8UC1, const_cast<uint8_t*>(frames[k].pixels));
        std::vector<cv::Point2f> corners;
        if (!find_corners(img, b, window, corners)) continue;
        if (v.first.empty()) v.first = img;
        v.object.push_back(obj);
        v.image.push_back(std::move(corners));
    }
}

void thin(Views& v) {  // at most kMaxViews, evenly spread
    if (static_cast<int>(v.image.size()) <= kMaxViews) return;
    Views t;
    for (int k = 0; k < kMaxViews; ++k) {
        const size_t i = k * v.image.size() / kMaxViews;
        t.object.push_back(v.object[i]);
        t.image.push_back(v.image[i]);
    }
    v.object.swap(t.object);
    v.image.swap(t.image);
}

struct Stat {
    double sum = 0, sq = 0;
    int n = 0;
    void add(double x) { sum += x, sq += x * x, ++n; }
    double mean() const { return n ? sum / n : 0; }
    double sd_of_mean() const {  // the views' spread over sqrt(views)
        return n > 1 ? std::sqrt(std::max(0.0, (sq - sum * sum / n) / (n - 1)) / n) : 0;
    }
};

// Each view's pose of the board: the floor's normal (towards the camera) in
// the camera frame gives the height and the tilt, R_bc = Rz Ry(pitch)
// Rx(roll) x the straight-down mounting (firmware/config/camera_config).
void poses(const std::vector<cv::Mat>& rvecs, const std::vector<cv::Mat>& tvecs,
           BoardCalibration& out) {
    Stat h, pitch, roll;
    for (size_t k = 0; k < rvecs.size(); ++k) {
        cv::Mat R;
        cv::Rodrigues(rvecs[k], R);
        cv::Vec3d n(R.at<double>(0, 2), R.at<double>(1, 2), R.at<double>(2, 2));
        const cv::Vec3d t(tvecs[k].at<double>(0), tvecs[k].at<double>(1), tvecs[k].at<double>(2));
        if (n.dot(t) > 0) n = -n;
        h.add(-n.dot(t));
        pitch.add(std::asin(n[1]) * kDeg);
        roll.add(std::atan2(-n[0], -n[2]) * kDeg);
    }
    out.height_m = h.mean(), out.height_sd = h.sd_of_mean();
    out.pitch_deg = pitch.mean(), out.pitch_sd = pitch.sd_of_mean();
    out.roll_deg = roll.mean(), out.roll_sd = roll.sd_of_mean();
}

// OpenCV's fit from K and D as the first guess; the RMS reprojection error.
double fit(const Views& v, int w, int h, int flags, cv::Mat& K, cv::Mat& D,
           std::vector<cv::Mat>& rvecs, std::vector<cv::Mat>& tvecs) {
    flags |= cv::CALIB_USE_INTRINSIC_GUESS | cv::CALIB_ZERO_TANGENT_DIST | cv::CALIB_FIX_K3;
    return cv::calibrateCamera(v.object, v.image, {w, h}, K, D, rvecs, tvecs, flags);
}

// First the aspect ratio fy / fx, the focal length free, on up to 30 views;
// then everything else at the nominal focal length (their mean) with that
// aspect.
void calibrate(const Views& v, int w, int h, const CameraGeometry& nominal, BoardCalibration& out) {
    cv::Mat K =
        (cv::Mat_<double>(3, 3) << nominal.fx, 0, nominal.cx, 0, nominal.fy, nominal.cy, 0, 0, 1);
    cv::Mat D = (cv::Mat_<double>(1, 5) << nominal.k1, nominal.k2, 0, 0, 0);
    std::vector<cv::Mat> rvecs, tvecs;
    Views few;
    for (size_t k = 0; k < v.image.size(); k += std::max<size_t>(1, v.image.size() / 30)) {
        few.object.push_back(v.object[k]);
        few.image.push_back(v.image[k]);
    }
    cv::Mat K1 = K.clone(), D1 = D.clone();
    fit(few, w, h, 0, K1, D1, rvecs, tvecs);
    const double aspect = K1.at<double>(1, 1) / K1.at<double>(0, 0),
                 f = 0.5 * (nominal.fx + nominal.fy);
    K.at<double>(0, 0) = 2 * f / (1 + aspect);
    K.at<double>(1, 1) = 2 * f * aspect / (1 + aspect);
    out.rms_px = fit(v, w, h, cv::CALIB_FIX_FOCAL_LENGTH, K, D, rvecs, tvecs);
    out.camera = nominal;
    out.camera.fx = K.at<double>(0, 0);
    out.camera.fy = K.at<double>(1, 1);
    out.camera.cx = K.at<double>(0, 2);
    out.camera.cy = K.at<double>(1, 2);
    out.camera.k1 = D.at<double>(0);
    out.camera.k2 = D.at<double>(1);
    out.camera.p1 = out.camera.p2 = 0;
    poses(rvecs, tvecs, out);
    out.camera.height_m = out.height_m;
}

}  // namespace

bool calibrate_board(const std::vector<GreyFrame>& frames, int width, int height,
                     const BoardSpec& board, const CameraGeometry& nominal, BoardCalibration& out,
                     std::string& why) {
    out = BoardCalibration{};
    const double square_px = board.square_mm * 1e-3 / nominal.metres_per_pixel();
    const int window = std::clamp(static_cast<int>(square_px / 4), 3, 11);
    Views v;
    search(frames, width, height, board, window, v, out.frames);
    out.views = static_cast<int>(v.image.size());
    if (out.views == 0) return why = why_not_found(frames, width, height, board), false;
    const cv::Size seen = squares_in_view(v.first);
    if (seen.width * seen.height > board.cols * board.rows)
        return why = wrong_size(seen, board), false;
    if (out.views < kMinViews) {
        why = "the whole board was in view in only " + std::to_string(out.views) + " of " +
              std::to_string(out.frames) + " frames searched; record at least " +
              std::to_string(kMinViews) +
              ": drive slowly over the board and turn in place on it, the whole board in the "
              "image";
        return false;
    }
    thin(v);
    calibrate(v, width, height, nominal, out);
    const double ratio = out.height_m / nominal.height_m;
    if (ratio < 0.7 || ratio > 1.4) {
        char text[256];
        std::snprintf(text, sizeof text,
                      "the board puts the camera %.1f mm above the floor where the "
                      "configuration says %.1f mm: measure a printed square (is it %.2f mm?) "
                      "and give --square-mm",
                      1e3 * out.height_m, 1e3 * nominal.height_m, board.square_mm);
        return why = text, false;
    }
    return true;
}

std::string board_svg(const BoardSpec& b) {
    const double s = b.square_mm, w = (b.cols + 2) * s, h = (b.rows + 2) * s;
    const double text_mm = 3.5, page_w = std::max(w, 170.0), page_h = h + 3.5 * text_mm;
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%gmm\" height=\"%gmm\" "
                  "viewBox=\"0 0 %g %g\">\n<rect width=\"%g\" height=\"%g\" fill=\"white\"/>\n",
                  page_w, page_h, page_w, page_h, page_w, page_h);
    std::string out = buf;
    for (int j = 0; j < b.rows; ++j)
        for (int i = (j % 2); i < b.cols; i += 2) {  // the first square dark
            std::snprintf(buf, sizeof buf,
                          "<rect x=\"%g\" y=\"%g\" width=\"%g\" height=\"%g\" fill=\"black\"/>\n",
                          (i + 1) * s, (j + 1) * s, s, s);
            out += buf;
        }
    std::snprintf(buf, sizeof buf,
                  "<text x=\"%g\" y=\"%g\" font-family=\"sans-serif\" font-size=\"%g\">suelo "
                  "calibration board: %d x %d squares of %g mm (%g x %g mm)</text>\n"
                  "<text x=\"%g\" y=\"%g\" font-family=\"sans-serif\" font-size=\"%g\">print at "
                  "100 %% (no fit to page), check a square measures %g mm; give --squares %dx%d "
                  "--square-mm %g</text>\n</svg>\n",
                  s, h + 1.2 * text_mm, text_mm, b.cols, b.rows, s, b.cols * s, b.rows * s, s,
                  h + 2.6 * text_mm, 0.7 * text_mm, s, b.cols, b.rows, s);
    return out + buf;
}

}  // namespace suelo
