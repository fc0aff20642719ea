#pragma once
/// @file trajectory_writer.hpp  Per-frame trajectory files of an odometry run
/// (mvnav/odometry_run.hpp): the project CSV (cm and degrees, one row per frame), the TUM
/// format ("time_s x_m y_m z_m qx qy qz qw", a '#' header line, as evo reads it) or the KITTI
/// pose format (12 numbers a line: the 3x4 [R | t] of the pose, row-major, metres, no header).
/// TUM and KITTI poses are the rotation centre's in the start frame, REP-103 axes (x forward,
/// y left, z up); KITTI's own ground truth uses the camera's axes instead.
#include "mvnav/export.hpp"
#include "mvnav/odometry_run.hpp"

#include <ostream>
#include <string>
#include <string_view>

namespace mvnav::io {

enum class TrajectoryFormat { kCsv, kTum, kKitti };

/// The format named "csv", "tum" or "kitti". Throws ConfigError for another name.
[[nodiscard]] MVNAV_API TrajectoryFormat trajectory_format(std::string_view name);

/// The header line of a format, with its line end (empty for KITTI).
[[nodiscard]] MVNAV_API const char* trajectory_header(TrajectoryFormat format) noexcept;
/// Appends one row's line, with its line end, to `out`.
MVNAV_API void append_trajectory_line(std::string& out, const OdometryRow& row, TrajectoryFormat format);

/// Writes the header, then one line per write(). Not thread-safe.
class MVNAV_API TrajectoryWriter {
 public:
  TrajectoryWriter(std::ostream& out, TrajectoryFormat format);
  void write(const OdometryRow& row);

 private:
  std::ostream* out_;
  TrajectoryFormat format_;
  std::string line_;
};

}  // namespace mvnav::io
