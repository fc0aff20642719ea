#include "robot_flags.hpp"


namespace mvnav::tools {

void add_robot_flags(CLI::App& app, RobotFlags& f) {
  const char* group = "Robot (Pioneer 2 over its serial port)";
  app.add_option("--pioneer", f.port,
                 "drive a Pioneer 2 on this serial port (or mvnav-pioneer-sim's pty) and stop it within the frame "
                 "that raises PANIC")
      ->group(group);
  app.add_option("--pioneer-baud", f.baud, "baud rate of --pioneer")
      ->check(CLI::IsMember({9600, 19200, 38400, 57600, 115200}))
      ->group(group)
      ->capture_default_str();
  app.add_option("--drive-cm-s", f.drive_cm_s,
                 "with --pioneer: drive forward at this speed until PANIC (0 = only stop it on PANIC)")
      ->check(CLI::Range(0.0, 100.0))
      ->group(group)
      ->capture_default_str();
  app.add_option("--panic-stop", f.panic_stop,
                 "with --pioneer: stop (decelerate within the robot's limits), estop (E_STOP: at once), or auto "
                 "(E_STOP when braking at --decel-mm-s2 after 150 ms latency would not end 10 cm short of the nearest "
                 "floor in view, else STOP)")
      ->check(CLI::IsMember({"auto", "stop", "estop"}))
      ->group(group)
      ->capture_default_str();
  app.add_option("--decel-mm-s2", f.decel_mm_s2, "with --panic-stop auto: the robot's STOP deceleration, mm/s^2")
      ->check(CLI::Range(10.0, 10000.0))
      ->group(group)
      ->capture_default_str();
  app.add_option("--wheel-log", f.wheel_log,
                 "with --pioneer: per-frame CSV of the wheel-encoder odometry next to the visual one")
      ->group(group);
}

pioneer::RobotLinkParams RobotFlags::to_params() const {
  pioneer::RobotLinkParams p;
  p.drive_m_s = drive_cm_s / 100.0;
  p.braking.mode = panic_stop == "estop" ? pioneer::PanicStop::kEStop
                   : panic_stop == "stop" ? pioneer::PanicStop::kStop
                                          : pioneer::PanicStop::kAuto;
  p.braking.decel_m_s2 = decel_mm_s2 / 1000.0;
  return p;
}

}  // namespace mvnav::tools
