#pragma once
// Per-frame trajectory output of mvnav-odom: the project CSV or the TUM format.
#include "mvnav/motion_field.hpp"
#include "mvnav/vodometry.hpp"

#include <ostream>
#include <string>

namespace mvnav::tools {

enum class TrajectoryFormat { kCsv, kTum };

class TrajectoryWriter {
 public:
  TrajectoryWriter(std::ostream& out, TrajectoryFormat format);
  void write(const MotionField& field, const OdometryStep& step, const VOdometry& vo);

 private:
  std::ostream* out_;
  TrajectoryFormat format_;
  std::string line_;
};

}  // namespace mvnav::tools
