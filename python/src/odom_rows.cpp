// STAND-IN for mvnav-odom's row building; see odom_rows.hpp.
#include "odom_rows.hpp"

#include "mvnav/camera.hpp"

namespace mvnav::python {

OdomRow odometry_row(const PipelineFrame& f, const MotionField& raw, OdometryMethod method) {
  OdomRow r;
  r.frame = raw.frame_index();
  r.time_s = raw.time_s();
  r.type = to_char(raw.type());
  // The planar method reports its fit's dominant class and inliers, the thesis its vote.
  const bool planar = method == OdometryMethod::kPlanar;
  r.motion = planar ? to_string(f.planar.dominant) : to_string(f.step.motion);
  r.valid_blocks = planar ? f.planar.inliers : f.step.valid_blocks;
  r.step_cm = (planar ? f.planar.forward_m : f.step.forward_m) * 100.0;
  r.step_deg = rad_to_deg(planar ? f.planar.yaw_rad : f.step.yaw_rad);
  r.distance_cm = f.distance_m * 100.0;
  r.angle_deg = rad_to_deg(f.turn_rad);
  r.x_cm = f.pose.x_m * 100.0;
  r.y_cm = f.pose.y_m * 100.0;
  r.yaw_deg = rad_to_deg(f.pose.yaw_rad);
  return r;
}

double odometry_search_range_px(std::string_view codec_name) {
  // As mvnav-odom's known_search_range_px(): only H.263 has a fixed absolute range.
  return codec_name == "h263" ? 16.0 : 0.0;
}

}  // namespace mvnav::python
