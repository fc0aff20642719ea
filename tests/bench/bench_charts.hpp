#pragma once
// bench_charts: SVG figures of the benchmarks' tables (thesis Figs 7.2-7.13 for odometry,
// 7.15-7.19 for precipices), drawn with mvnav::viz. Small on purpose: the benches build the
// records, these functions group them and write the files.
#include "mvnav/viz/svg.hpp"

#include <string>
#include <vector>

namespace mvnav::bench {

/// Writes `svg` to `path` as "<path>.part", renamed once complete. Throws std::runtime_error
/// naming the file on failure.
void write_svg_file(const std::string& path, const std::string& svg);

/// One odometry run's end result.
struct ErrorRecord {
  std::string surface;     ///< label, e.g. "Lab (brick)"
  std::string kind;        ///< "forward", "backward", "left", "right"
  int level = 0;           ///< speed cm/s (translation) or angle deg (rotation)
  std::string filter;      ///< "mean" or "median"
  bool calibrated = false;
  int run = 0;
  double error_pct = 0.0;  ///< (measured - true) / true * 100
};

/// The odometry figures for one filter and calibration, into `dir` (must exist):
///  - error_<kind>_<first surface>.svg   error % per run at each speed/angle (Figs 7.2, 7.3, 7.8, 7.9)
///  - std_<kind>.svg                     standard deviation of error % per speed/angle, one
///                                       line per surface (Figs 7.4, 7.5, 7.10, 7.11)
///  - mae_<kind>.svg                     mean absolute error % likewise (Figs 7.6, 7.7, 7.12, 7.13)
/// for each kind present. File names are prefixed with `prefix`. Returns the paths written.
std::vector<std::string> write_odometry_charts(const std::string& dir, const std::vector<ErrorRecord>& records,
                                               const std::string& filter = "mean", bool calibrated = true,
                                               const std::string& prefix = "odometry_");

}  // namespace mvnav::bench
