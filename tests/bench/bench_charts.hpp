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

namespace mvnav::bench {

/// One precipice run's result for one detector method (bench_precipice.cpp).
struct StopRecord {
  std::string edge;        ///< edge kind label, e.g. "paper", "stairwell", "step18"
  std::string method;      ///< "default", "thesis", "slope"
  std::string approach;    ///< "front", "left", "right"
  int speed_cm_s = 0;
  bool panicked = false;
  double panic_cm = 0.0;       ///< camera foot point to the edge at the first PANIC, cm
  double standstill_cm = 0.0;  ///< the same where the robot comes to rest (stop model), cm
};

/// The precipice figures (thesis Figs 7.15-7.19) into `dir` (must exist), per edge kind:
///  - <prefix><edge>_speed.svg  distance to the edge at PANIC and at standstill per speed,
///                              head on, mean over the runs that PANICked, one line per
///                              method and distance (Figs 7.15-7.17);
///  - <prefix><edge>_side.svg   the same at 15 cm/s as bars for Left / Front / Right
///                              (Figs 7.18-7.19, Tables 7.6/7.7).
/// Missed runs (no PANIC) are left out of the means and counted in the legend names.
/// Returns the paths written.
std::vector<std::string> write_precipice_charts(const std::string& dir, const std::vector<StopRecord>& records,
                                                const std::string& prefix = "precipice_");

}  // namespace mvnav::bench
