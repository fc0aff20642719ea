#include "mvnav/viz/svg.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

namespace mvnav::viz {

namespace {

/// Colours of successive series (Okabe-Ito, readable by colour-blind readers).
constexpr std::array<const char*, 8> kSeriesColours = {"#0072B2", "#D55E00", "#009E73", "#CC79A7",
                                                       "#E69F00", "#56B4E9", "#F0E442", "#000000"};

std::string num(double v) {
  if (std::abs(v) < 5e-4) v = 0.0;  // no "-0.000"
  return fmt::format("{:.3f}", v);
}

/// Tick label: as few decimals as the step needs.
std::string tick_label(double v, double step) {
  int decimals = 0;
  for (double s = step; decimals < 6 && std::abs(s - std::round(s)) > 1e-9 * std::max(1.0, std::abs(step)); s *= 10)
    ++decimals;
  if (std::abs(v) < step * 1e-9) v = 0.0;
  return fmt::format("{:.{}f}", v, decimals);
}

/// A tiny SVG builder: elements appended in order, the document closed by str().
class Svg {
 public:
  Svg(double w, double h) {
    out_ = fmt::format(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
        "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"{0}\" height=\"{1}\" "
        "viewBox=\"0 0 {0} {1}\" font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\">\n"
        "<rect x=\"0\" y=\"0\" width=\"{0}\" height=\"{1}\" fill=\"#ffffff\"/>\n",
        num(w), num(h));
  }
  void raw(std::string_view s) { out_.append(s); }
  void line(double x0, double y0, double x1, double y1, std::string_view stroke, double width,
            std::string_view extra = {}) {
    out_ += fmt::format("<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"{}\" stroke-width=\"{}\"{}/>\n", num(x0),
                        num(y0), num(x1), num(y1), stroke, num(width), extra);
  }
  void rect(double x, double y, double w, double h, std::string_view fill, std::string_view extra = {}) {
    out_ += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{}\"{}/>\n", num(x), num(y), num(w),
                        num(h), fill, extra);
  }
  void circle(double x, double y, double r, std::string_view fill, std::string_view stroke, double width) {
    out_ += fmt::format("<circle cx=\"{}\" cy=\"{}\" r=\"{}\" fill=\"{}\" stroke=\"{}\" stroke-width=\"{}\"/>\n", num(x),
                        num(y), num(r), fill, stroke, num(width));
  }
  /// anchor: start, middle or end; rotate: degrees about (x, y).
  void text(double x, double y, std::string_view s, double size, std::string_view anchor = "start",
            std::string_view fill = "#000000", double rotate = 0.0, std::string_view weight = "normal") {
    std::string tr;
    if (rotate != 0.0) tr = fmt::format(" transform=\"rotate({} {} {})\"", num(rotate), num(x), num(y));
    out_ += fmt::format("<text x=\"{}\" y=\"{}\" font-size=\"{}\" text-anchor=\"{}\" fill=\"{}\" font-weight=\"{}\"{}>{}</text>\n",
                        num(x), num(y), num(size), anchor, fill, weight, tr, xml_escape(s));
  }
  /// An arrow from (x0, y0) to (x1, y1): a line plus a filled triangular head of `head` px.
  void arrow(double x0, double y0, double x1, double y1, std::string_view colour, double width, double head) {
    const double dx = x1 - x0, dy = y1 - y0, len = std::hypot(dx, dy);
    if (!(len > 0.0)) return;
    const double ux = dx / len, uy = dy / len;
    const double bx = x1 - ux * head, by = y1 - uy * head;
    line(x0, y0, bx, by, colour, width);
    out_ += fmt::format("<polygon points=\"{},{} {},{} {},{}\" fill=\"{}\"/>\n", num(x1), num(y1),
                        num(bx - uy * head * 0.45), num(by + ux * head * 0.45), num(bx + uy * head * 0.45),
                        num(by - ux * head * 0.45), colour);
  }
  std::string str() {
    out_ += "</svg>\n";
    return std::move(out_);
  }

 private:
  std::string out_;
};

void require_size(double w, double h, std::string_view what) {
  if (!(w > 0.0) || !(h > 0.0) || !std::isfinite(w) || !std::isfinite(h))
    throw ConfigError(fmt::format("{}: width_px and height_px must be positive, got {} x {}", what, w, h));
}

/// Linear map of [lo, hi] to [a, b].
struct Axis {
  double lo, hi, a, b;
  [[nodiscard]] double operator()(double v) const noexcept { return a + (v - lo) / (hi - lo) * (b - a); }
};

/// Axes frame with ticks, grid, labels and title; returns (x axis, y axis) maps.
struct Frame {
  double left, top, right, bottom;  // plot area in px
};

void draw_axes(Svg& svg, const Frame& f, const std::vector<double>* xticks, const std::vector<double>& yticks,
               const Axis& xa, const Axis& ya, std::string_view title, std::string_view x_label, std::string_view y_label) {
  svg.text((f.left + f.right + 190) / 2, 24, title, 14, "middle", "#000000", 0.0, "bold");
  const double ystep = yticks.size() > 1 ? yticks[1] - yticks[0] : 1.0;
  for (const double t : yticks) {
    const double y = ya(t);
    svg.line(f.left, y, f.right, y, t == 0.0 ? "#808080" : "#e0e0e0", t == 0.0 ? 1.2 : 1.0);
    svg.text(f.left - 6, y + 4, tick_label(t, ystep), 11, "end");
  }
  if (xticks != nullptr) {
    const double xstep = xticks->size() > 1 ? (*xticks)[1] - (*xticks)[0] : 1.0;
    for (const double t : *xticks) {
      const double x = xa(t);
      svg.line(x, f.top, x, f.bottom, "#e0e0e0", 1.0);
      svg.text(x, f.bottom + 16, tick_label(t, xstep), 11, "middle");
    }
  }
  svg.line(f.left, f.bottom, f.right, f.bottom, "#000000", 1.2);
  svg.line(f.left, f.top, f.left, f.bottom, "#000000", 1.2);
  svg.text((f.left + f.right) / 2, f.bottom + 38, x_label, 13, "middle");
  svg.text(f.left - 48, (f.top + f.bottom) / 2, y_label, 13, "middle", "#000000", -90.0);
}

void legend_box(Svg& svg, double x, double y, const std::vector<std::string>& names, bool bars) {
  for (std::size_t i = 0; i < names.size(); ++i) {
    const char* c = kSeriesColours[i % kSeriesColours.size()];
    const double yy = y + static_cast<double>(i) * 20.0;
    if (bars) {
      svg.rect(x, yy - 9, 16, 12, c);
    } else {
      svg.line(x, yy - 3, x + 20, yy - 3, c, 2.0);
      svg.circle(x + 10, yy - 3, 3.5, c, c, 1.0);
    }
    svg.text(x + 26, yy + 1, names[i], 12);
  }
}

std::pair<double, double> finite_range(const std::vector<double>& v) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const double x : v)
    if (std::isfinite(x)) {
      lo = std::min(lo, x);
      hi = std::max(hi, x);
    }
  return {lo, hi};
}

}  // namespace

std::string xml_escape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20 && c != '\t' && c != '\n') out += '?';
        else out += c;
    }
  }
  return out;
}

std::vector<double> nice_ticks(double lo, double hi, int max_ticks) {
  if (!std::isfinite(lo) || !std::isfinite(hi)) return {0.0, 1.0};
  if (lo > hi) std::swap(lo, hi);
  if (hi - lo < 1e-12 * std::max(1.0, std::abs(lo))) {
    const double d = std::max(1.0, std::abs(lo) * 0.1);
    lo -= d;
    hi += d;
  }
  max_ticks = std::max(2, max_ticks);
  const double raw = (hi - lo) / (max_ticks - 1);
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  double step = 10 * p;
  for (const double m : {1.0, 2.0, 5.0, 10.0})
    if (m * p >= raw) {
      step = m * p;
      break;
    }
  const double first = std::floor(lo / step + 1e-9) * step;
  std::vector<double> t;
  for (double v = first; v < hi + step * 0.999; v += step) t.push_back(std::abs(v) < step * 1e-9 ? 0.0 : v);
  if (t.size() < 2) t.push_back(t.back() + step);
  return t;
}

namespace {

constexpr const char* kMapEstimate = "#0072B2";
constexpr const char* kMapTruth = "#009E73";
constexpr const char* kMapError = "#D55E00";

/// Where the trajectory map's grid lies (cm) and how it is drawn (px).
struct MapLayout {
  double xmin = 0.0, xmax = 0.0, ymin = 0.0, ymax = 0.0;  ///< grid extent, cm
  double grid = 0.0;                                      ///< grid spacing, cm
  double left = 70, right = 24, top = 44;
  double s = 0.0;                 ///< px per cm
  double plot_h = 0.0, bottom_y = 0.0, height = 0.0;
  [[nodiscard]] double px(double x_cm) const { return left + (x_cm - xmin) * s; }
  [[nodiscard]] double py(double y_cm) const { return top + (ymax - y_cm) * s; }
};

/// Checks the map and lays it out: at least min_extent around the data, then out to grid
/// lines plus one cell of margin; the grid coarsens until about 50 cells span the data.
MapLayout map_layout(const TrajectoryMap& map) {
  if (!(map.grid_cm > 0.0) || !(map.min_extent_cm > 0.0) || !(map.width_px > 0.0) || !std::isfinite(map.grid_cm) ||
      !std::isfinite(map.min_extent_cm) || !std::isfinite(map.width_px))
    throw ConfigError(fmt::format("trajectory map: grid_cm {}, min_extent_cm {} and width_px {} must be positive",
                                  map.grid_cm, map.min_extent_cm, map.width_px));
  if (map.estimate.empty()) throw ConfigError("trajectory map: the estimated path is empty");
  double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin, ymin = xmin, ymax = -xmin;
  for (const auto* path : {&map.estimate, &map.truth})
    for (const Pose2& p : *path) {
      if (!std::isfinite(p.x_m) || !std::isfinite(p.y_m) || !std::isfinite(p.yaw_rad))
        throw ConfigError("trajectory map: a pose is not finite");
      xmin = std::min(xmin, p.x_m * 100);
      xmax = std::max(xmax, p.x_m * 100);
      ymin = std::min(ymin, p.y_m * 100);
      ymax = std::max(ymax, p.y_m * 100);
    }
  auto widen = [&](double& lo, double& hi) {
    const double span = hi - lo;
    if (span < map.min_extent_cm) {
      const double c = (lo + hi) / 2;
      lo = c - map.min_extent_cm / 2;
      hi = c + map.min_extent_cm / 2;
    }
  };
  widen(xmin, xmax);
  widen(ymin, ymax);
  double grid = map.grid_cm;
  for (int k = 0; std::max(xmax - xmin, ymax - ymin) / grid > 50.0; ++k) grid *= (k % 3 == 1) ? 2.5 : 2.0;
  MapLayout l;
  l.grid = grid;
  l.xmin = (std::floor(xmin / grid) - 1) * grid;
  l.ymin = (std::floor(ymin / grid) - 1) * grid;
  l.xmax = (std::ceil(xmax / grid) + 1) * grid;
  l.ymax = (std::ceil(ymax / grid) + 1) * grid;
  l.s = (map.width_px - l.left - l.right) / (l.xmax - l.xmin);
  l.plot_h = (l.ymax - l.ymin) * l.s;
  l.bottom_y = l.top + l.plot_h;
  const int legend_lines = map.truth.empty() ? 3 : 5;
  l.height = l.bottom_y + 56 + legend_lines * 20.0 + 10;
  return l;
}

/// The grid (every 5th line stronger, labelled), its frame and the axis labels.
void draw_map_grid(Svg& svg, const MapLayout& l) {
  const long lines_x = std::lround((l.xmax - l.xmin) / l.grid), lines_y = std::lround((l.ymax - l.ymin) / l.grid);
  const double major = l.grid * 5;
  auto is_major = [&](double v) { return std::abs(v / major - std::round(v / major)) < 1e-6; };
  for (long i = 0; i <= lines_x; ++i) {
    const double v = l.xmin + static_cast<double>(i) * l.grid;
    const bool mj = is_major(v);
    svg.line(l.px(v), l.top, l.px(v), l.bottom_y, mj ? "#a0a0a0" : "#e4e4e4", mj ? 1.2 : 0.8);
    if (mj || lines_x <= 12) svg.text(l.px(v), l.bottom_y + 16, tick_label(v, l.grid), 11, "middle");
  }
  for (long i = 0; i <= lines_y; ++i) {
    const double v = l.ymin + static_cast<double>(i) * l.grid;
    const bool mj = is_major(v);
    svg.line(l.left, l.py(v), l.left + (l.xmax - l.xmin) * l.s, l.py(v), mj ? "#a0a0a0" : "#e4e4e4", mj ? 1.2 : 0.8);
    if (mj || lines_y <= 12) svg.text(l.left - 6, l.py(v) + 4, tick_label(v, l.grid), 11, "end");
  }
  svg.rect(l.left, l.top, (l.xmax - l.xmin) * l.s, l.plot_h, "none", " stroke=\"#000000\" stroke-width=\"1.2\"");
  svg.text(l.left + (l.xmax - l.xmin) * l.s / 2, l.bottom_y + 36, "x (cm), forward at the start", 13, "middle");
  svg.text(l.left - 46, l.top + l.plot_h / 2, "y (cm), left at the start", 13, "middle", "#000000", -90.0);
}

/// The paths, in cm inside the "map" group.
void draw_map_paths(Svg& svg, const MapLayout& l, const TrajectoryMap& map) {
  svg.raw(fmt::format("<g id=\"map\" transform=\"matrix({} 0 0 {} {} {})\">\n", fmt::format("{:.6f}", l.s),
                      fmt::format("{:.6f}", -l.s), fmt::format("{:.6f}", l.left - l.xmin * l.s),
                      fmt::format("{:.6f}", l.top + l.ymax * l.s)));
  auto polyline = [&](const std::vector<Pose2>& path, std::string_view id, std::string_view colour,
                      std::string_view extra) {
    std::string pts;
    pts.reserve(path.size() * 20);
    for (const Pose2& p : path) {
      if (!pts.empty()) pts += ' ';
      pts += fmt::format("{:.3f},{:.3f}", p.x_m * 100, p.y_m * 100);
    }
    // Stroke widths and dashes in cm (the group's units), so every renderer draws 2.5 px.
    svg.raw(fmt::format("<polyline id=\"{}\" points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{:.4f}\" "
                        "stroke-linejoin=\"round\"{}/>\n",
                        id, pts, colour, 2.5 / l.s, extra));
  };
  if (!map.truth.empty())
    polyline(map.truth, "truth", kMapTruth, fmt::format(" stroke-dasharray=\"{:.4f} {:.4f}\"", 6 / l.s, 4 / l.s));
  polyline(map.estimate, "estimate", kMapEstimate, "");
  svg.raw("</g>\n");
}

/// Start and end poses with heading arrows (in px; map y is up, the picture's y down), and
/// the dashed end-point error to the truth.
void draw_map_poses(Svg& svg, const MapLayout& l, const TrajectoryMap& map) {
  const double arrow_len = std::clamp(0.06 * (l.xmax - l.xmin) * l.s, 18.0, 60.0);
  auto pose_arrow = [&](const Pose2& p, std::string_view colour, bool start) {
    const double x = l.px(p.x_m * 100), y = l.py(p.y_m * 100);
    const double hx = std::cos(p.yaw_rad), hy = -std::sin(p.yaw_rad);
    if (start) svg.circle(x, y, 5, "#ffffff", colour, 2);
    else svg.circle(x, y, 4, colour, colour, 1);
    svg.arrow(x, y, x + hx * arrow_len, y + hy * arrow_len, colour, 2, 9);
  };
  if (!map.truth.empty()) {
    pose_arrow(map.truth.front(), kMapTruth, true);
    pose_arrow(map.truth.back(), kMapTruth, false);
  }
  pose_arrow(map.estimate.front(), kMapEstimate, true);
  pose_arrow(map.estimate.back(), kMapEstimate, false);
  if (map.truth.empty()) return;
  const Pose2& a = map.estimate.back();
  const Pose2& b = map.truth.back();
  svg.raw(fmt::format("<line id=\"end-error\" x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"{}\" "
                      "stroke-width=\"2\" stroke-dasharray=\"3 3\"/>\n",
                      num(l.px(a.x_m * 100)), num(l.py(a.y_m * 100)), num(l.px(b.x_m * 100)), num(l.py(b.y_m * 100)),
                      kMapError));
}

/// The legend: end poses, the end-point error against the truth, the markers and the grid.
void draw_map_legend(Svg& svg, const MapLayout& l, const TrajectoryMap& map) {
  double ly = l.bottom_y + 62;
  const double lx = l.left;
  svg.line(lx, ly - 4, lx + 28, ly - 4, kMapEstimate, 2.5);
  const Pose2& e = map.estimate.back();
  svg.text(lx + 36, ly, fmt::format("{}: end x {:.1f} cm, y {:.1f} cm, heading {:.1f} deg", map.estimate_label,
                                    e.x_m * 100, e.y_m * 100, e.yaw_rad * 180.0 / std::numbers::pi),
           12);
  ly += 20;
  if (!map.truth.empty()) {
    svg.line(lx, ly - 4, lx + 28, ly - 4, kMapTruth, 2.5, " stroke-dasharray=\"6 4\"");
    const Pose2& t = map.truth.back();
    svg.text(lx + 36, ly, fmt::format("{}: end x {:.1f} cm, y {:.1f} cm, heading {:.1f} deg", map.truth_label,
                                      t.x_m * 100, t.y_m * 100, t.yaw_rad * 180.0 / std::numbers::pi),
             12);
    ly += 20;
    const double err_cm = std::hypot(e.x_m - t.x_m, e.y_m - t.y_m) * 100;
    const double err_deg = wrap_angle_rad(e.yaw_rad - t.yaw_rad) * 180.0 / std::numbers::pi;
    svg.line(lx, ly - 4, lx + 28, ly - 4, kMapError, 2, " stroke-dasharray=\"3 3\"");
    svg.text(lx + 36, ly, fmt::format("end-point error {:.2f} cm, heading error {:+.2f} deg", err_cm, err_deg), 12);
    ly += 20;
  }
  svg.circle(lx + 14, ly - 4, 5, "#ffffff", "#404040", 2);
  svg.text(lx + 36, ly, "start pose, arrow = heading", 12);
  ly += 20;
  svg.circle(lx + 14, ly - 4, 4, "#404040", "#404040", 1);
  svg.text(lx + 36, ly,
           fmt::format("end pose; grid {} cm ({} cm bold)", tick_label(l.grid, l.grid), tick_label(l.grid * 5, l.grid)),
           12);
}

}  // namespace

std::string trajectory_map_svg(const TrajectoryMap& map) {
  const MapLayout l = map_layout(map);
  Svg svg(map.width_px, l.height);
  svg.text(map.width_px / 2, 26, map.title, 16, "middle", "#000000", 0.0, "bold");
  draw_map_grid(svg, l);
  draw_map_paths(svg, l, map);
  draw_map_poses(svg, l, map);
  draw_map_legend(svg, l, map);
  return svg.str();
}

std::string line_chart_svg(const LineChart& chart) {
  require_size(chart.width_px, chart.height_px, "line chart");
  std::vector<double> xs, ys;
  for (const Series& s : chart.series)
    for (const auto& [x, y] : s.points)
      if (std::isfinite(x) && std::isfinite(y)) {
        xs.push_back(x);
        ys.push_back(y);
      }
  if (xs.empty()) throw ConfigError(fmt::format("line chart '{}': no series has a finite point", chart.title));
  auto [xlo, xhi] = finite_range(xs);
  auto [ylo, yhi] = chart.y_range ? *chart.y_range : finite_range(ys);
  if (!chart.y_range) {
    ylo = std::min(ylo, 0.0);
    yhi = std::max(yhi, 0.0);
  }
  const std::vector<double> xt = nice_ticks(xlo, xhi, 8), yt = nice_ticks(ylo, yhi, 7);
  const Frame f{72, 40, chart.width_px - 190, chart.height_px - 56};
  const Axis xa{xt.front(), xt.back(), f.left, f.right};
  const Axis ya{yt.front(), yt.back(), f.bottom, f.top};
  Svg svg(chart.width_px, chart.height_px);
  draw_axes(svg, f, &xt, yt, xa, ya, chart.title, chart.x_label, chart.y_label);
  std::vector<std::string> names;
  for (std::size_t i = 0; i < chart.series.size(); ++i) {
    const Series& s = chart.series[i];
    names.push_back(s.name);
    const char* c = kSeriesColours[i % kSeriesColours.size()];
    std::string pts;
    auto flush = [&] {
      if (!pts.empty())
        svg.raw(fmt::format("<polyline class=\"series\" points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"2\"/>\n",
                            pts, c));
      pts.clear();
    };
    for (const auto& [x, y] : s.points) {
      if (!std::isfinite(x) || !std::isfinite(y)) {
        flush();
        continue;
      }
      if (!pts.empty()) pts += ' ';
      pts += fmt::format("{},{}", num(xa(x)), num(ya(y)));
    }
    flush();
    for (const auto& [x, y] : s.points)
      if (std::isfinite(x) && std::isfinite(y)) svg.circle(xa(x), ya(y), 3.5, c, c, 1);
  }
  legend_box(svg, f.right + 18, f.top + 12, names, false);
  return svg.str();
}

std::string bar_chart_svg(const BarChart& chart) {
  require_size(chart.width_px, chart.height_px, "bar chart");
  const std::size_t ng = chart.group_labels.size(), ns = chart.series_names.size();
  if (ng == 0 || ns == 0) throw ConfigError(fmt::format("bar chart '{}': needs groups and series", chart.title));
  if (chart.values.size() != ng)
    throw ConfigError(fmt::format("bar chart '{}': {} rows of values for {} groups", chart.title, chart.values.size(), ng));
  std::vector<double> all{0.0};
  for (std::size_t g = 0; g < ng; ++g) {
    if (chart.values[g].size() != ns)
      throw ConfigError(fmt::format("bar chart '{}': group {} has {} values for {} series", chart.title, g,
                                    chart.values[g].size(), ns));
    all.insert(all.end(), chart.values[g].begin(), chart.values[g].end());
  }
  const auto [ylo, yhi] = finite_range(all);
  const std::vector<double> yt = nice_ticks(ylo, yhi, 7);
  const Frame f{72, 40, chart.width_px - 190, chart.height_px - 56};
  const Axis ya{yt.front(), yt.back(), f.bottom, f.top};
  Svg svg(chart.width_px, chart.height_px);
  draw_axes(svg, f, nullptr, yt, Axis{0, 1, f.left, f.right}, ya, chart.title, chart.x_label, chart.y_label);
  const double gw = (f.right - f.left) / static_cast<double>(ng);
  const double bw = gw * 0.8 / static_cast<double>(ns);
  const double y0 = ya(0.0);
  for (std::size_t g = 0; g < ng; ++g) {
    const double gx = f.left + gw * static_cast<double>(g) + gw * 0.1;
    for (std::size_t s = 0; s < ns; ++s) {
      const double v = chart.values[g][s];
      if (!std::isfinite(v)) continue;
      const double y = ya(v);
      svg.rect(gx + bw * static_cast<double>(s), std::min(y, y0), bw * 0.92, std::abs(y - y0),
               kSeriesColours[s % kSeriesColours.size()], " class=\"bar\"");
    }
    svg.text(f.left + gw * (static_cast<double>(g) + 0.5), f.bottom + 16, chart.group_labels[g], 11, "middle");
  }
  svg.line(f.left, y0, f.right, y0, "#000000", 1.0);
  legend_box(svg, f.right + 18, f.top + 12, chart.series_names, true);
  return svg.str();
}

}  // namespace mvnav::viz
