#pragma once
/// @file robot_flags.hpp  mvnav-cliff's optional Pioneer (--pioneer DEV), driven and stopped
/// by the library's RobotLink (mvnav/pioneer/robot_link.hpp), with its --wheel-log.
#include "mvnav/pioneer/robot_link.hpp"

#include <CLI/CLI.hpp>

#include <string>

namespace mvnav::tools {

/// Flags of the Pioneer link (group "Robot").
struct RobotFlags {
  std::string port;                 ///< --pioneer DEV; empty = no robot
  int baud = 9600;                  ///< --pioneer-baud
  double drive_cm_s = 0.0;          ///< --drive-cm-s: forward speed while CLEAR (0 = do not drive)
  std::string panic_stop = "auto";  ///< --panic-stop auto|stop|estop
  double decel_mm_s2 = 300.0;       ///< --decel-mm-s2: the robot's STOP deceleration (P2OS default)
  std::string wheel_log;            ///< --wheel-log FILE: wheel vs visual odometry per frame

  [[nodiscard]] bool enabled() const noexcept { return !port.empty(); }
  [[nodiscard]] pioneer::RobotLinkParams to_params() const;
};

/// Adds --pioneer, --pioneer-baud, --drive-cm-s, --panic-stop, --decel-mm-s2, --wheel-log.
void add_robot_flags(CLI::App& app, RobotFlags& flags);

}  // namespace mvnav::tools
