#pragma once
// Per-frame trajectory output of mvnav-odom: the project CSV or the TUM format.
#include "mvnav/motion_field.hpp"
#include "mvnav/pose2.hpp"

#include <ostream>
#include <string>

namespace mvnav::tools {

enum class TrajectoryFormat { kCsv, kTum };

/// One output row: the frame's step and the accumulated state after it.
struct TrajectoryRow {
  const char* motion = "STOP";  ///< motion class name (the dominant one for planar)
  int valid_blocks = 0;
  double step_m = 0.0;       ///< signed forward step
  double step_rad = 0.0;     ///< signed turn, CCW positive
  double distance_m = 0.0;   ///< accumulated signed travel
  double angle_rad = 0.0;    ///< accumulated turn
  Pose2 pose{};              ///< rotation centre in the start frame
};

class TrajectoryWriter {
 public:
  TrajectoryWriter(std::ostream& out, TrajectoryFormat format);
  void write(const MotionField& field, const TrajectoryRow& row);

 private:
  std::ostream* out_;
  TrajectoryFormat format_;
  std::string line_;
};

}  // namespace mvnav::tools
