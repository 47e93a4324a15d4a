// Small SVG figures written as text: trajectories seen from above (estimate
// against ground truth), and the error-surface views. No library needed for
// a handful of lines and rectangles.
#pragma once

#include <string>
#include <vector>

namespace suelo {

struct XY {
    double x, y;
};

struct Series {
    std::string label;
    std::string colour;  // any SVG colour
    std::vector<XY> points;
    bool dashed = false;
};

// Top view of the series (x forward at start = up, y left = left), equal
// axes, with a scale bar. Returns false when the file cannot be written.
bool write_trajectory_svg(const std::string& path, const std::string& title,
                          const std::vector<Series>& series);

// Heat map of a w x h cost grid (row-major) with the marked cell, next to an
// isometric wireframe of the same surface. paths: polylines drawn on both,
// in cell units (x 0..w-1, y 0..h-1), with a legend.
bool write_surface_svg(const std::string& path, const std::string& title,
                       const std::vector<double>& cost, int w, int h, int mark_x, int mark_y,
                       double sub_x, double sub_y, const std::vector<Series>& paths = {});

struct ChartAxes {
    std::string x_label, y_label;
    bool log_x = false;  // for times spanning decades
};

// An x-y chart: each series a line through its points (a dot on each), axes
// with the data's range, a legend.
bool write_chart_svg(const std::string& path, const std::string& title, const ChartAxes& axes,
                     const std::vector<Series>& series);

struct ChartLine {
    std::string label;
    std::string colour;
    std::vector<double> y;  // one per category; NaN: no value (the line breaks)
    int mark = -1;          // the category ringed on this line (the best), -1: none
};

// A line chart over categories (a sweep's tests, or one parameter's values),
// y from 0, a dot per value. Returns false when the file cannot be written.
bool write_line_chart_svg(const std::string& path, const std::string& title,
                          const std::string& x_label, const std::string& y_label,
                          const std::vector<std::string>& categories,
                          const std::vector<ChartLine>& lines);

}  // namespace suelo
