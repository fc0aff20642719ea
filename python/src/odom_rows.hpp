#pragma once
// mvnav-odom's per-frame CSV row in the CSV's units (cm, degrees), from the library's
// OdometryRow (mvnav/odometry_run.hpp), so Python returns what the tool writes.
#include "mvnav/motion_field.hpp"
#include "mvnav/pipeline.hpp"

#include <cstdint>
#include <string>
#include <string_view>

namespace mvnav::python {

/// One row of `mvnav-odom FILE` (CSV columns frame,time_s,type,motion,valid_blocks,step_cm,
/// step_deg,distance_cm,angle_deg,x_cm,y_cm,yaw_deg), unrounded (the CSV prints 6 and 4 decimals).
struct OdomRow {
  std::int64_t frame = 0;
  double time_s = 0.0;
  char type = '?';
  std::string motion;
  int valid_blocks = 0;
  double step_cm = 0.0;
  double step_deg = 0.0;
  double distance_cm = 0.0;
  double angle_deg = 0.0;
  double x_cm = 0.0;
  double y_cm = 0.0;
  double yaw_deg = 0.0;
};

/// The row mvnav-odom writes for pipeline frame `f` of decoded field `raw`.
[[nodiscard]] OdomRow odometry_row(const PipelineFrame& f, const MotionField& raw, OdometryMethod method);

/// The search range mvnav-odom assumes for a file of this codec without --search-range-px (px).
[[nodiscard]] double odometry_search_range_px(std::string_view codec_name);

}  // namespace mvnav::python
