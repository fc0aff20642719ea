#include "mvnav/io/trajectory_writer.hpp"

#include "mvnav/camera.hpp"
#include "mvnav/error.hpp"

#include <fmt/format.h>

#include <cmath>
#include <iterator>

namespace mvnav::io {

TrajectoryFormat trajectory_format(std::string_view name) {
  if (name == "csv") return TrajectoryFormat::kCsv;
  if (name == "tum") return TrajectoryFormat::kTum;
  if (name == "kitti") return TrajectoryFormat::kKitti;
  throw ConfigError(fmt::format("trajectory format '{}': expected csv, tum or kitti", name));
}

const char* trajectory_header(TrajectoryFormat format) noexcept {
  if (format == TrajectoryFormat::kCsv)
    return "frame,time_s,type,motion,valid_blocks,step_cm,step_deg,distance_cm,angle_deg,x_cm,y_cm,yaw_deg\n";
  if (format == TrajectoryFormat::kKitti) return "";
  return "# timestamp tx ty tz qx qy qz qw (TUM; s, m; rotation centre in the start frame)\n";
}

void append_trajectory_line(std::string& out, const OdometryRow& r, TrajectoryFormat format) {
  if (format == TrajectoryFormat::kCsv) {
    fmt::format_to(std::back_inserter(out), "{},{:.6f},{},{},{},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f}\n",
                   r.frame, r.time_s, to_char(r.type), to_string(r.motion), r.valid_blocks, r.step_m * 100.0,
                   rad_to_deg(r.step_rad), r.distance_m * 100.0, rad_to_deg(r.angle_rad), r.pose.x_m * 100.0,
                   r.pose.y_m * 100.0, rad_to_deg(r.pose.yaw_rad));
  } else if (format == TrajectoryFormat::kKitti) {
    const double c = std::cos(r.pose.yaw_rad), s = std::sin(r.pose.yaw_rad);
    fmt::format_to(std::back_inserter(out), "{:.9f} {:.9f} 0 {:.6f} {:.9f} {:.9f} 0 {:.6f} 0 0 1 0\n", c, -s,
                   r.pose.x_m, s, c, r.pose.y_m);
  } else {
    fmt::format_to(std::back_inserter(out), "{:.6f} {:.6f} {:.6f} 0 0 0 {:.9f} {:.9f}\n", r.time_s, r.pose.x_m,
                   r.pose.y_m, std::sin(r.pose.yaw_rad / 2), std::cos(r.pose.yaw_rad / 2));
  }
}

TrajectoryWriter::TrajectoryWriter(std::ostream& out, TrajectoryFormat format) : out_(&out), format_(format) {
  *out_ << trajectory_header(format_);
}

void TrajectoryWriter::write(const OdometryRow& row) {
  line_.clear();
  append_trajectory_line(line_, row, format_);
  out_->write(line_.data(), static_cast<std::streamsize>(line_.size()));
}

}  // namespace mvnav::io
