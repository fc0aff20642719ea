#include "robot_link.hpp"

#include "mvnav/error.hpp"
#include "mvnav/pioneer/braking.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>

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

RobotLink::RobotLink(const RobotFlags& flags, const std::atomic<bool>* interrupt) : flags_(flags) {
  port_ = std::make_unique<pioneer::PosixSerialPort>(flags.port, flags.baud);
  pioneer::DriverOptions options;
  options.interrupt = interrupt;
  driver_ = std::make_unique<pioneer::PioneerDriver>(*port_, options);
  driver_->connect();
  if (flags.drive_cm_s > 0.0) {
    driver_->enable_motors(true);
    if (!driver_->wait_for_motors(true, std::chrono::milliseconds(2000)))
      throw pioneer::SerialError(fmt::format("{}: the robot did not report its motors enabled within 2 s", flags.port));
  }
}

RobotLink::~RobotLink() {
  if (!driver_) return;
  if (driving_ || stops_sent_ == 0) driver_->try_stop();
  try {
    driver_->close();
  } catch (...) {  // best effort on the way out: the robot's watchdog stops it anyway
  }
}

std::string RobotLink::describe() const {
  const auto& id = driver_->identity();
  return fmt::format("{} ({} {}) on {}", id.name, id.robot_class, id.subclass, flags_.port);
}

void RobotLink::start_driving() {
  if (flags_.drive_cm_s <= 0.0) return;
  driver_->set_velocity(flags_.drive_cm_s / 100.0, 0.0);
  driving_ = true;
}

void RobotLink::service() { driver_->poll(std::chrono::milliseconds(0)); }

bool RobotLink::panic_stop(double near_view_m, double margin_m) {
  if (stops_sent_ > 0 && !driving_) return false;
  mvnav::pioneer::BrakingParams b;
  b.mode = flags_.panic_stop == "estop" ? mvnav::pioneer::PanicStop::kEStop
           : flags_.panic_stop == "stop" ? mvnav::pioneer::PanicStop::kStop
                                         : mvnav::pioneer::PanicStop::kAuto;
  b.latency_s = flags_.latency_s;
  b.decel_m_s2 = flags_.decel_mm_s2 / 1000.0;
  b.margin_m = margin_m;
  const bool estop = mvnav::pioneer::panic_stop(*driver_, b, near_view_m);
  driving_ = false;
  ++stops_sent_;
  return estop;
}

void RobotLink::stop() noexcept {
  if (stops_sent_ > 0 && !driving_) return;
  driver_->try_stop();
  driving_ = false;
  ++stops_sent_;
}

void write_wheel_log_header(std::ostream& os) {
  os << "frame,time_s,visual_distance_cm,visual_angle_deg,wheel_x_cm,wheel_y_cm,wheel_yaw_deg,wheel_distance_cm,"
        "wheel_vel_cm_s,commanded_forward\n";
}

void write_wheel_log_row(std::ostream& os, std::int64_t frame, double time_s, double visual_distance_m,
                         double visual_turn_rad, const pioneer::RobotState& wheel, bool commanded_forward) {
  constexpr double kDeg = 180.0 / std::numbers::pi;
  os << fmt::format("{},{:.6f},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f},{:d}\n", frame, time_s,
                    visual_distance_m * 100.0, visual_turn_rad * kDeg, wheel.pose.x_m * 100.0, wheel.pose.y_m * 100.0,
                    wheel.pose.yaw_rad * kDeg, wheel.distance_m * 100.0, wheel.vel_m_s * 100.0, commanded_forward);
}

}  // namespace mvnav::tools
