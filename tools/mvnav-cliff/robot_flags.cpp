#include "robot_flags.hpp"

#include "flag_group.hpp"

namespace mvnav::tools {

void add_robot_flags(CLI::App& app, RobotFlags& f) {
  const FlagGroup group(app, "Robot (Pioneer 2 over its serial port)");
  group.add("--pioneer", f.port, R"(drive a Pioneer 2 on this serial port (or mvnav-pioneer-sim's pty) and stop it
      within the frame that raises PANIC)");
  group.with_default("--pioneer-baud", f.baud, "baud rate of --pioneer")
      ->check(CLI::IsMember({9600, 19200, 38400, 57600, 115200}));
  group.with_default("--drive-cm-s", f.drive_cm_s, R"(with --pioneer: drive forward at this speed until PANIC (0 =
      only stop it on PANIC))")
      ->check(CLI::Range(0.0, 100.0));
  group.with_default("--panic-stop", f.panic_stop, R"(with --pioneer: stop (decelerate within the robot's limits),
      estop (E_STOP: at once), or auto (E_STOP when braking at --decel-mm-s2 after 150 ms latency would not end 10 cm
      short of the nearest floor in view, else STOP))")
      ->check(CLI::IsMember({"auto", "stop", "estop"}));
  group.with_default("--decel-mm-s2", f.decel_mm_s2, "with --panic-stop auto: the robot's STOP deceleration, mm/s^2")
      ->check(CLI::Range(10.0, 10000.0));
  group.add("--wheel-log", f.wheel_log, R"(with --pioneer: per-frame CSV of the wheel-encoder odometry next to the
      visual one)");
}

pioneer::RobotLinkParams RobotFlags::to_params() const {
  pioneer::RobotLinkParams p;
  p.drive_m_s = drive_cm_s / 100.0;
  p.braking.mode = pioneer::panic_stop_from_string(panic_stop).value_or(pioneer::PanicStop::kAuto);
  p.braking.decel_m_s2 = decel_mm_s2 / 1000.0;
  return p;
}

}  // namespace mvnav::tools
