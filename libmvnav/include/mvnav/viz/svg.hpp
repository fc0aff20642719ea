#pragma once
/// @file svg.hpp  Vector pictures as SVG 1.1 text: the trajectory map (the thesis' map view,
/// Fig 6.3: the path on a metric grid) and the bar and line charts of the benchmarks (thesis
/// Figs 7.2-7.13, 7.15-7.19). Every picture has a title, a legend and units on its axes.
///
/// The functions return the document as a string (pure, no I/O); callers write it (tools
/// through their .part-then-rename output files). Text is XML-escaped. Numbers are written
/// with a fixed number of decimals, so the output is deterministic.
#include "mvnav/export.hpp"
#include "mvnav/pose2.hpp"

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace mvnav::viz {

/// `text` with &, <, >, " and ' replaced by XML entities; control characters other than
/// tab and newline (not allowed in XML 1.0) become '?'.
[[nodiscard]] MVNAV_API std::string xml_escape(std::string_view text);

/// "Nice" axis ticks (steps of 1, 2 or 5 times a power of ten) covering [lo, hi] with at
/// most about `max_ticks` ticks; lo == hi gives a small range around it.
/// @return ascending tick values; the first <= lo and the last >= hi.
[[nodiscard]] MVNAV_API std::vector<double> nice_ticks(double lo, double hi, int max_ticks = 8);

/// The trajectory map.
///
/// Frame: the start frame of the odometry (REP-103): x forward at the start, y to the
/// left; drawn with x to the right and y up, equal scale on both axes, in cm. The grid has
/// a line every grid_cm and covers at least min_extent_cm x min_extent_cm (the thesis'
/// 100 x 100 cm map) around the data.
/// Elements a reader (or a test) can find: the estimated path is the polyline with
/// id="estimate", the true path id="truth", both with points in cm inside the group
/// id="map" whose transform maps cm to the picture.
struct TrajectoryMap {
  std::string title = "Trajectory";
  std::vector<Pose2> estimate;   ///< estimated poses of the rotation centre, m/rad, in order
  std::vector<Pose2> truth;      ///< optional true poses (same frame)
  std::string estimate_label = "estimate (visual odometry)";
  std::string truth_label = "truth";
  double grid_cm = 10.0;         ///< grid spacing (> 0); every 5th line is stronger
  double min_extent_cm = 100.0;  ///< the grid covers at least this in x and in y
  double width_px = 720.0;       ///< picture width; the height follows the data's aspect
};

/// The map as an SVG document. Start and end poses are drawn with heading arrows; with a
/// truth path the end-point error (distance between the last poses, cm, and its heading
/// difference, deg) is drawn as a dashed segment and stated in the legend.
/// Throws ConfigError when grid_cm, min_extent_cm or width_px is not positive, when the
/// estimate is empty, or when a pose is not finite.
[[nodiscard]] MVNAV_API std::string trajectory_map_svg(const TrajectoryMap& map);

/// One line of a line chart: (x, y) points drawn in order; NaN y values leave a gap.
struct Series {
  std::string name;
  std::vector<std::pair<double, double>> points;
};

/// A line chart (x and y axes linear, ticks from nice_ticks()).
struct LineChart {
  std::string title;
  std::string x_label;   ///< with the unit, e.g. "speed (cm/s)"
  std::string y_label;   ///< with the unit, e.g. "MAE of error (%)"
  std::vector<Series> series;
  std::optional<std::pair<double, double>> y_range{};  ///< fixed y range; default: from the data (and 0)
  double width_px = 720.0;
  double height_px = 420.0;
};

/// The chart as an SVG document (one polyline with markers per series, legend at the right).
/// Throws ConfigError for a non-positive size or when no series has a finite point.
[[nodiscard]] MVNAV_API std::string line_chart_svg(const LineChart& chart);

/// Grouped bars: groups along x (e.g. speeds), one bar per series in each group (e.g.
/// surfaces). values[g][s] is series s in group g; NaN leaves the bar out. Negative values
/// hang below the zero line.
struct BarChart {
  std::string title;
  std::string x_label;
  std::string y_label;
  std::vector<std::string> series_names;
  std::vector<std::string> group_labels;
  std::vector<std::vector<double>> values;
  double width_px = 720.0;
  double height_px = 420.0;
};

/// The chart as an SVG document. Throws ConfigError for a non-positive size, no groups or
/// series, or a values table whose shape does not match the labels.
[[nodiscard]] MVNAV_API std::string bar_chart_svg(const BarChart& chart);

}  // namespace mvnav::viz
