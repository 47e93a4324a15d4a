#include "app/svg_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "base/durable_file.h"

namespace suelo {
namespace {

std::string escape(const std::string& s) {
    std::string o;
    for (char c : s) {
        if (c == '<')
            o += "&lt;";
        else if (c == '>')
            o += "&gt;";
        else if (c == '&')
            o += "&amp;";
        else
            o += c;
    }
    return o;
}

// Viridis-like ramp from dark blue (low) to yellow (high).
std::string ramp(double t) {
    t = std::clamp(t, 0.0, 1.0);
    const double r = 68 + t * (253 - 68), g = 1 + t * (231 - 1),
                 b = 84 + (1 - t) * 0 + t * (37 - 84);
    char buf[16];
    std::snprintf(buf, sizeof buf, "#%02x%02x%02x", static_cast<int>(r), static_cast<int>(g),
                  static_cast<int>(b));
    return buf;
}

// Where write_surface_svg puts things: the heat map's cells and the
// wireframe's projection.
struct SurfaceLayout {
    const std::vector<double>& cost;
    int w, h;
    double lo, range;
    double cell, ox, oy;        // heat map
    double ix, iy, ux, uy, hz;  // wireframe
    // The surface's height under a point between cells (bilinear).
    double height(double x, double y) const {
        const int x0 = std::clamp(static_cast<int>(std::floor(x)), 0, w - 1),
                  y0 = std::clamp(static_cast<int>(std::floor(y)), 0, h - 1);
        const int x1 = std::min(x0 + 1, w - 1), y1 = std::min(y0 + 1, h - 1);
        const double fx = std::clamp(x - x0, 0.0, 1.0), fy = std::clamp(y - y0, 0.0, 1.0);
        auto c = [&](int cx, int cy) { return cost[static_cast<size_t>(cy) * w + cx]; };
        return (1 - fy) * ((1 - fx) * c(x0, y0) + fx * c(x1, y0)) +
               fy * ((1 - fx) * c(x0, y1) + fx * c(x1, y1));
    }
};

// The paths: on the heat map at cell centres, on the wireframe at the
// surface's height under them; a legend between the two.
void draw_paths(FILE* f, const std::vector<Series>& paths, const SurfaceLayout& l) {
    int row = 0;
    for (const auto& s : paths) {
        const char* dash = s.dashed ? " stroke-dasharray=\"4,3\"" : "";
        std::fprintf(f, "<polyline fill=\"none\" stroke=\"%s\" stroke-width=\"2\"%s points=\"",
                     s.colour.c_str(), dash);
        for (const XY& p : s.points)
            std::fprintf(f, "%.1f,%.1f ", l.ox + (p.x + 0.5) * l.cell, l.oy + (p.y + 0.5) * l.cell);
        std::fprintf(f,
                     "\"/>\n<polyline fill=\"none\" stroke=\"%s\" stroke-width=\"2\"%s points=\"",
                     s.colour.c_str(), dash);
        for (const XY& p : s.points)
            std::fprintf(f, "%.1f,%.1f ", l.ix + (p.x * l.ux - p.y * l.uy) * 0.9,
                         l.iy + (p.x * l.ux + p.y * l.uy) * 0.45 -
                             l.hz * (l.height(p.x, p.y) - l.lo) / l.range);
        std::fprintf(f,
                     "\"/>\n<line x1=\"420\" y1=\"%d\" x2=\"445\" y2=\"%d\" stroke=\"%s\" "
                     "stroke-width=\"3\"%s/><text x=\"450\" y=\"%d\">%s</text>\n",
                     52 + 15 * row, 52 + 15 * row, s.colour.c_str(), dash, 56 + 15 * row,
                     escape(s.label).c_str());
        ++row;
    }
}

// A round step for about five ticks up to `top`.
double tick_step(double top) {
    const double raw = top / 5, mag = std::pow(10.0, std::floor(std::log10(raw)));
    return raw / mag >= 5 ? 5 * mag : raw / mag >= 2 ? 2 * mag : mag;
}

double chart_top(const std::vector<ChartLine>& lines) {
    double top = 0;
    for (const auto& l : lines)
        for (double v : l.y)
            if (std::isfinite(v)) top = std::max(top, v);
    return top > 0 ? top * 1.1 : 1.0;
}

// The frame: y axis with its ticks and grid, the categories under x.
void chart_axes(FILE* f, double x0, double y0, double w, double h, double top,
                const std::vector<std::string>& categories) {
    const double step = tick_step(top);
    for (double v = 0; v <= top; v += step) {
        const double y = y0 + h - h * v / top;
        std::fprintf(f,
                     "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#ddd\"/>"
                     "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"end\">%g</text>\n",
                     x0, y, x0 + w, y, x0 - 6, y + 4, v);
    }
    std::fprintf(f,
                 "<polyline fill=\"none\" stroke=\"black\" points=\"%.1f,%.1f %.1f,%.1f "
                 "%.1f,%.1f\"/>\n",
                 x0, y0, x0, y0 + h, x0 + w, y0 + h);
    const double dx = w / static_cast<double>(categories.size());
    for (size_t i = 0; i < categories.size(); ++i) {
        const double x = x0 + dx * (static_cast<double>(i) + 0.5), y = y0 + h + 14;
        std::fprintf(f,
                     "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"end\" "
                     "transform=\"rotate(-35 %.1f %.1f)\">%s</text>\n",
                     x, y, x, y, escape(categories[i]).c_str());
    }
}

void chart_line(FILE* f, const ChartLine& l, double x0, double y0, double dx, double h,
                double top) {
    auto px = [&](size_t i) { return x0 + dx * (static_cast<double>(i) + 0.5); };
    auto py = [&](double v) { return y0 + h - h * v / top; };
    bool open = false;
    for (size_t i = 0; i < l.y.size(); ++i) {
        const bool have = std::isfinite(l.y[i]);
        if (have && !open)
            std::fprintf(f, "<polyline fill=\"none\" stroke=\"%s\" stroke-width=\"1.5\" points=\"",
                         l.colour.c_str());
        if (!have && open) std::fprintf(f, "\"/>\n");
        open = have;
        if (have) std::fprintf(f, "%.1f,%.1f ", px(i), py(l.y[i]));
    }
    if (open) std::fprintf(f, "\"/>\n");
    for (size_t i = 0; i < l.y.size(); ++i)
        if (std::isfinite(l.y[i]))
            std::fprintf(f, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"3\" fill=\"%s\"/>\n", px(i),
                         py(l.y[i]), l.colour.c_str());
    if (l.mark >= 0 && static_cast<size_t>(l.mark) < l.y.size() && std::isfinite(l.y[l.mark]))
        std::fprintf(f,
                     "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"7\" fill=\"none\" stroke=\"%s\" "
                     "stroke-width=\"2\"/>\n",
                     px(l.mark), py(l.y[l.mark]), l.colour.c_str());
}

}  // namespace

bool write_line_chart_svg(const std::string& path, const std::string& title,
                          const std::string& x_label, const std::string& y_label,
                          const std::vector<std::string>& categories,
                          const std::vector<ChartLine>& lines) {
    if (categories.empty()) return false;
    const double x0 = 70, y0 = 40, h = 300;
    const double w = std::max(480.0, 36.0 * static_cast<double>(categories.size()));
    const double legend_y = y0 + h + 110, height = legend_y + 18.0 * lines.size() + 10;
    // Durably, never over a device or a FIFO (base/durable_file.h).
    DurableFile out;
    std::string error;
    if (!out.open(path, error)) return false;
    FILE* f = out.stream();
    std::fprintf(f,
                 "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" height=\"%.0f\" "
                 "font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%%\" "
                 "height=\"100%%\" fill=\"white\"/>\n<text x=\"%.0f\" y=\"22\" "
                 "font-size=\"14\">%s</text>\n<text x=\"14\" y=\"%.0f\" transform=\"rotate(-90 14 "
                 "%.0f)\" text-anchor=\"middle\">%s</text>\n<text x=\"%.0f\" y=\"%.0f\" "
                 "text-anchor=\"middle\">%s</text>\n",
                 x0 + w + 30, height, x0, escape(title).c_str(), y0 + h / 2, y0 + h / 2,
                 escape(y_label).c_str(), x0 + w / 2, y0 + h + 90, escape(x_label).c_str());
    const double top = chart_top(lines);
    chart_axes(f, x0, y0, w, h, top, categories);
    const double dx = w / static_cast<double>(categories.size());
    for (size_t i = 0; i < lines.size(); ++i) {
        chart_line(f, lines[i], x0, y0, dx, h, top);
        const double ly = legend_y + 18.0 * i;
        std::fprintf(f,
                     "<line x1=\"%.0f\" y1=\"%.0f\" x2=\"%.0f\" y2=\"%.0f\" stroke=\"%s\" "
                     "stroke-width=\"3\"/><text x=\"%.0f\" y=\"%.0f\">%s</text>\n",
                     x0, ly, x0 + 25, ly, lines[i].colour.c_str(), x0 + 32, ly + 4,
                     escape(lines[i].label).c_str());
    }
    const bool marked =
        std::any_of(lines.begin(), lines.end(), [](const ChartLine& l) { return l.mark >= 0; });
    if (marked)
        std::fprintf(f, "<text x=\"%.0f\" y=\"%.0f\">ringed: the best</text>\n", x0 + w - 100,
                     legend_y);
    std::fprintf(f, "</svg>\n");
    return out.commit(error);
}

bool write_trajectory_svg(const std::string& path, const std::string& title,
                          const std::vector<Series>& series) {
    double minx = 1e300, maxx = -1e300, miny = 1e300, maxy = -1e300;
    for (const auto& s : series)
        for (const auto& p : s.points) {
            minx = std::min(minx, p.x);
            maxx = std::max(maxx, p.x);
            miny = std::min(miny, p.y);
            maxy = std::max(maxy, p.y);
        }
    if (minx > maxx) minx = maxx = miny = maxy = 0;
    const double span = std::max({maxx - minx, maxy - miny, 1e-3});
    const double size = 560, pad = 40, k = size / span;
    // Durably, never over a device or a FIFO (base/durable_file.h).
    DurableFile out;
    std::string error;
    if (!out.open(path, error)) return false;
    FILE* f = out.stream();
    // Screen: right = -y (robot's right), up = +x (forward at start).
    auto sx = [&](const XY& p) { return pad + (maxy - p.y) * k; };
    auto sy = [&](const XY& p) { return pad + (maxx - p.x) * k; };
    std::fprintf(f,
                 "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" height=\"%.0f\" "
                 "font-family=\"sans-serif\" font-size=\"13\">\n<rect width=\"100%%\" "
                 "height=\"100%%\" fill=\"white\"/>\n<text x=\"%.0f\" y=\"22\">%s</text>\n",
                 size + 2 * pad, size + 2 * pad + 20 + 15.0 * series.size(), pad,
                 escape(title).c_str());
    int row = 0;
    for (const auto& s : series) {
        std::fprintf(f, "<polyline fill=\"none\" stroke=\"%s\" stroke-width=\"1.5\" points=\"",
                     s.colour.c_str());
        const size_t step = std::max<size_t>(1, s.points.size() / 4000);
        for (size_t i = 0; i < s.points.size(); i += step)
            std::fprintf(f, "%.1f,%.1f ", sx(s.points[i]), sy(s.points[i]));
        std::fprintf(f, "\"/>\n");
        const double ly = size + 2 * pad + 10 + 15 * row++;
        std::fprintf(f,
                     "<line x1=\"%.0f\" y1=\"%.0f\" x2=\"%.0f\" y2=\"%.0f\" stroke=\"%s\" "
                     "stroke-width=\"3\"/><text x=\"%.0f\" y=\"%.0f\">%s</text>\n",
                     pad, ly, pad + 25, ly, s.colour.c_str(), pad + 32, ly + 4,
                     escape(s.label).c_str());
    }
    // Scale bar: a round length near a fifth of the span.
    const double raw = span / 5, mag = std::pow(10.0, std::floor(std::log10(raw)));
    const double bar = raw / mag >= 5 ? 5 * mag : raw / mag >= 2 ? 2 * mag : mag;
    const double bx = size + pad - bar * k, by = size + 2 * pad - 12;
    std::fprintf(f,
                 "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"black\" "
                 "stroke-width=\"2\"/><text x=\"%.1f\" y=\"%.1f\">%g mm</text>\n</svg>\n",
                 bx, by, bx + bar * k, by, bx, by - 5, bar * 1e3);
    return out.commit(error);
}

bool write_surface_svg(const std::string& path, const std::string& title,
                       const std::vector<double>& cost, int w, int h, int mx, int my, double sub_x,
                       double sub_y, const std::vector<Series>& paths) {
    if (w <= 0 || h <= 0 || cost.size() != static_cast<size_t>(w) * h) return false;
    const double lo = *std::min_element(cost.begin(), cost.end());
    const double hi = *std::max_element(cost.begin(), cost.end());
    const double range = hi > lo ? hi - lo : 1;
    // Durably, never over a device or a FIFO (base/durable_file.h).
    DurableFile out;
    std::string error;
    if (!out.open(path, error)) return false;
    FILE* f = out.stream();
    const double cell = 360.0 / std::max(w, h), ox = 20, oy = 40;
    std::fprintf(f,
                 "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"900\" height=\"440\" "
                 "font-family=\"sans-serif\" font-size=\"13\">\n<rect width=\"100%%\" "
                 "height=\"100%%\" fill=\"white\"/>\n<text x=\"20\" y=\"22\">%s</text>\n",
                 escape(title).c_str());
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            std::fprintf(f,
                         "<rect x=\"%.2f\" y=\"%.2f\" width=\"%.2f\" height=\"%.2f\" "
                         "fill=\"%s\"/>\n",
                         ox + x * cell, oy + y * cell, cell + 0.05, cell + 0.05,
                         ramp((cost[static_cast<size_t>(y) * w + x] - lo) / range).c_str());
    std::fprintf(f,
                 "<circle cx=\"%.2f\" cy=\"%.2f\" r=\"%.1f\" fill=\"none\" stroke=\"red\" "
                 "stroke-width=\"2\"/>\n",
                 ox + (mx + sub_x + 0.5) * cell, oy + (my + sub_y + 0.5) * cell,
                 std::max(3.0, cell * 0.6));
    // Isometric wireframe: rows and columns as polylines, height = cost.
    const double ix = 600, iy = 300, ux = 150.0 / w, uy = 150.0 / h, hz = 200;
    auto px = [&](int x, int y) { return ix + (x * ux - y * uy) * 0.9; };
    auto py = [&](int x, int y) {
        return iy + (x * ux + y * uy) * 0.45 -
               hz * (cost[static_cast<size_t>(y) * w + x] - lo) / range;
    };
    for (int y = 0; y < h; ++y) {
        std::fprintf(f, "<polyline fill=\"none\" stroke=\"#335\" stroke-width=\"0.6\" points=\"");
        for (int x = 0; x < w; ++x)
            std::fprintf(f, "%.1f,%.1f ", px(x, y), py(x, y));
        std::fprintf(f, "\"/>\n");
    }
    for (int x = 0; x < w; ++x) {
        std::fprintf(f, "<polyline fill=\"none\" stroke=\"#335\" stroke-width=\"0.6\" points=\"");
        for (int y = 0; y < h; ++y)
            std::fprintf(f, "%.1f,%.1f ", px(x, y), py(x, y));
        std::fprintf(f, "\"/>\n");
    }
    std::fprintf(f, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"4\" fill=\"red\"/>\n", px(mx, my),
                 py(mx, my));
    draw_paths(f, paths, SurfaceLayout{cost, w, h, lo, range, cell, ox, oy, ix, iy, ux, uy, hz});
    std::fprintf(f,
                 "<text x=\"20\" y=\"425\">cost %.0f .. %.0f; red: the aligner's optimum</text>\n"
                 "</svg>\n",
                 lo, hi);
    return out.commit(error);
}

namespace {

// A chart's data range, padded; on a log axis, decades.
struct Range {
    double lo = 1e300, hi = -1e300;
    void add(double v) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
    }
    void finish(bool log) {
        if (lo > hi) lo = hi = log ? 1 : 0;
        if (log) {
            lo = std::pow(10.0, std::floor(std::log10(lo)));
            hi = std::pow(10.0, std::ceil(std::log10(hi)));
        }
        if (hi <= lo) hi = lo + 1;
    }
};

// Where a chart's values land in its plot area.
struct ChartArea {
    Range rx, ry;
    bool log_x = false;
    static constexpr double x0 = 70, y0 = 40, pw = 520, ph = 360;

    double tx(double x) const {
        const double t = log_x ? std::log10(std::max(x, rx.lo) / rx.lo) / std::log10(rx.hi / rx.lo)
                               : (x - rx.lo) / (rx.hi - rx.lo);
        return x0 + t * pw;
    }
    double ty(double y) const { return y0 + ph - (y - ry.lo) / (ry.hi - ry.lo) * ph; }
};

// The x range over every point (positive ones on a log axis), the y range
// from 0 over every point.
ChartArea chart_area(const ChartAxes& axes, const std::vector<Series>& series) {
    ChartArea a;
    a.log_x = axes.log_x;
    a.ry.add(0);
    for (const auto& s : series)
        for (const auto& p : s.points) {
            if (!axes.log_x || p.x > 0) a.rx.add(p.x);
            a.ry.add(p.y);
        }
    a.rx.finish(axes.log_x);
    a.ry.finish(false);
    return a;
}

// The title, the frame, five ticks per axis and the axes' labels.
void draw_chart_axes(FILE* f, const ChartArea& a, const std::string& title, const ChartAxes& axes) {
    const double x0 = a.x0, y0 = a.y0, pw = a.pw, ph = a.ph;
    std::fprintf(f,
                 "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"860\" height=\"460\" "
                 "font-family=\"sans-serif\" font-size=\"13\">\n<rect width=\"100%%\" "
                 "height=\"100%%\" fill=\"white\"/>\n<text x=\"%.0f\" y=\"22\">%s</text>\n"
                 "<rect x=\"%.0f\" y=\"%.0f\" width=\"%.0f\" height=\"%.0f\" fill=\"none\" "
                 "stroke=\"black\"/>\n",
                 x0, escape(title).c_str(), x0, y0, pw, ph);
    const Range &rx = a.rx, &ry = a.ry;
    for (int i = 0; i <= 4; ++i) {
        const double vx = axes.log_x ? rx.lo * std::pow(rx.hi / rx.lo, i / 4.0)
                                     : rx.lo + (rx.hi - rx.lo) * i / 4.0;
        const double vy = ry.lo + (ry.hi - ry.lo) * i / 4.0;
        std::fprintf(f,
                     "<text x=\"%.1f\" y=\"%.0f\" text-anchor=\"middle\">%.3g</text>\n"
                     "<text x=\"%.0f\" y=\"%.1f\" text-anchor=\"end\">%.3g</text>\n",
                     a.tx(vx), y0 + ph + 16, vx, x0 - 5, a.ty(vy) + 4, vy);
    }
    std::fprintf(f,
                 "<text x=\"%.0f\" y=\"%.0f\" text-anchor=\"middle\">%s</text>\n<text x=\"15\" "
                 "y=\"%.0f\" transform=\"rotate(-90 15 %.0f)\" text-anchor=\"middle\">%s</text>\n",
                 x0 + pw / 2, y0 + ph + 36, escape(axes.x_label).c_str(), y0 + ph / 2, y0 + ph / 2,
                 escape(axes.y_label).c_str());
}

// Each series a line with a dot per point, and its entry in the legend.
void draw_chart_series(FILE* f, const ChartArea& a, const std::vector<Series>& series) {
    int row = 0;
    for (const auto& s : series) {
        const char* dash = s.dashed ? " stroke-dasharray=\"5,3\"" : "";
        std::fprintf(f, "<polyline fill=\"none\" stroke=\"%s\" stroke-width=\"1.8\"%s points=\"",
                     s.colour.c_str(), dash);
        for (const auto& p : s.points)
            std::fprintf(f, "%.1f,%.1f ", a.tx(p.x), a.ty(p.y));
        std::fprintf(f, "\"/>\n");
        for (const auto& p : s.points)
            std::fprintf(f, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"3.5\" fill=\"%s\"/>\n", a.tx(p.x),
                         a.ty(p.y), s.colour.c_str());
        const double ly = a.y0 + 10 + 16 * row++;
        std::fprintf(f,
                     "<line x1=\"610\" y1=\"%.0f\" x2=\"635\" y2=\"%.0f\" stroke=\"%s\" "
                     "stroke-width=\"3\"%s/><text x=\"640\" y=\"%.0f\">%s</text>\n",
                     ly, ly, s.colour.c_str(), dash, ly + 4, escape(s.label).c_str());
    }
}

}  // namespace

bool write_chart_svg(const std::string& path, const std::string& title, const ChartAxes& axes,
                     const std::vector<Series>& series) {
    const ChartArea area = chart_area(axes, series);
    // Durably, never over a device or a FIFO (base/durable_file.h).
    DurableFile out;
    std::string error;
    if (!out.open(path, error)) return false;
    draw_chart_axes(out.stream(), area, title, axes);
    draw_chart_series(out.stream(), area, series);
    std::fprintf(out.stream(), "</svg>\n");
    return out.commit(error);
}

}  // namespace suelo
