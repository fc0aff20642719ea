#include "trajectory_writer.hpp"

#include <fmt/format.h>

#include <cmath>

namespace mvnav::tools {

TrajectoryWriter::TrajectoryWriter(std::ostream& out, TrajectoryFormat format) : out_(&out), format_(format) {
  if (format_ == TrajectoryFormat::kCsv)
    *out_ << "frame,time_s,type,motion,valid_blocks,step_cm,step_deg,distance_cm,angle_deg,x_cm,y_cm,yaw_deg\n";
  else
    *out_ << "# timestamp tx ty tz qx qy qz qw (TUM; s, m; rotation centre in the start frame)\n";
}

void TrajectoryWriter::write(const MotionField& field, const OdometryStep& step, const VOdometry& vo) {
  line_.clear();
  const Pose2& pose = vo.pose();
  if (format_ == TrajectoryFormat::kCsv) {
    fmt::format_to(std::back_inserter(line_), "{},{:.6f},{},{},{},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f}\n",
                   field.frame_index(), field.time_s(), to_char(field.type()), to_string(step.motion),
                   step.valid_blocks, step.forward_m * 100.0, rad_to_deg(step.yaw_rad), vo.distance_m() * 100.0,
                   rad_to_deg(vo.turn_rad()), pose.x_m * 100.0, pose.y_m * 100.0, rad_to_deg(pose.yaw_rad));
  } else {
    fmt::format_to(std::back_inserter(line_), "{:.6f} {:.6f} {:.6f} 0 0 0 {:.9f} {:.9f}\n", field.time_s(), pose.x_m,
                   pose.y_m, std::sin(pose.yaw_rad / 2), std::cos(pose.yaw_rad / 2));
  }
  out_->write(line_.data(), static_cast<std::streamsize>(line_.size()));
}

}  // namespace mvnav::tools
