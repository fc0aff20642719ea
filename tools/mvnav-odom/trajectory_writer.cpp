#include "trajectory_writer.hpp"

#include "mvnav/camera.hpp"

#include <fmt/format.h>

#include <cmath>

namespace mvnav::tools {

TrajectoryWriter::TrajectoryWriter(std::ostream& out, TrajectoryFormat format) : out_(&out), format_(format) {
  if (format_ == TrajectoryFormat::kCsv)
    *out_ << "frame,time_s,type,motion,valid_blocks,step_cm,step_deg,distance_cm,angle_deg,x_cm,y_cm,yaw_deg\n";
  else
    *out_ << "# timestamp tx ty tz qx qy qz qw (TUM; s, m; rotation centre in the start frame)\n";
}

void TrajectoryWriter::write(const MotionField& field, const TrajectoryRow& r) {
  line_.clear();
  if (format_ == TrajectoryFormat::kCsv) {
    fmt::format_to(std::back_inserter(line_), "{},{:.6f},{},{},{},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f}\n",
                   field.frame_index(), field.time_s(), to_char(field.type()), r.motion, r.valid_blocks,
                   r.step_m * 100.0, rad_to_deg(r.step_rad), r.distance_m * 100.0, rad_to_deg(r.angle_rad),
                   r.pose.x_m * 100.0, r.pose.y_m * 100.0, rad_to_deg(r.pose.yaw_rad));
  } else {
    fmt::format_to(std::back_inserter(line_), "{:.6f} {:.6f} {:.6f} 0 0 0 {:.9f} {:.9f}\n", field.time_s(), r.pose.x_m,
                   r.pose.y_m, std::sin(r.pose.yaw_rad / 2), std::cos(r.pose.yaw_rad / 2));
  }
  out_->write(line_.data(), static_cast<std::streamsize>(line_.size()));
}

}  // namespace mvnav::tools
