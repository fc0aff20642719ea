#include "odom_rows.hpp"

#include "mvnav/camera.hpp"
#include "mvnav/odometry_run.hpp"
#include "mvnav/search_limit.hpp"

namespace mvnav::python {

OdomRow odometry_row(const PipelineFrame& f, const MotionField& raw, OdometryMethod method) {
  const OdometryRow lib = mvnav::odometry_row(f, method);
  OdomRow r;
  r.frame = raw.frame_index();
  r.time_s = raw.time_s();
  r.type = to_char(raw.type());
  r.motion = to_string(lib.motion);
  r.valid_blocks = lib.valid_blocks;
  r.step_cm = lib.step_m * 100.0;
  r.step_deg = rad_to_deg(lib.step_rad);
  r.distance_cm = lib.distance_m * 100.0;
  r.angle_deg = rad_to_deg(lib.angle_rad);
  r.x_cm = lib.pose.x_m * 100.0;
  r.y_cm = lib.pose.y_m * 100.0;
  r.yaw_deg = rad_to_deg(lib.pose.yaw_rad);
  return r;
}

double odometry_search_range_px(std::string_view codec_name) { return known_search_range_px(codec_name); }

}  // namespace mvnav::python
