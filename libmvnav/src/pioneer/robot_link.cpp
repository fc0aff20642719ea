#include "mvnav/pioneer/robot_link.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>

#include <numbers>

namespace mvnav::pioneer {

RobotLink::RobotLink(std::unique_ptr<SerialPort> port, const RobotLinkParams& params, DriverOptions options)
    : params_(params), port_(std::move(port)) {
  if (!port_) throw ConfigError("robot link: no serial port");
  params_.braking.validate();
  driver_ = std::make_unique<PioneerDriver>(*port_, std::move(options));
  driver_->connect();
  if (params_.drive_m_s > 0.0) {
    driver_->enable_motors(true);
    if (!driver_->wait_for_motors(true, params_.motors_timeout))
      throw SerialError(fmt::format("{}: the robot did not report its motors enabled within {} s", port_->name(),
                                    std::chrono::duration<double>(params_.motors_timeout).count()));
  }
}

RobotLink::RobotLink(const std::string& device, int baud, const RobotLinkParams& params, DriverOptions options)
    : RobotLink(std::make_unique<PosixSerialPort>(device, baud), params, std::move(options)) {}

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
  return fmt::format("{} ({} {}) on {}", id.name, id.robot_class, id.subclass, port_->name());
}

void RobotLink::start_driving() {
  if (params_.drive_m_s <= 0.0) return;
  driver_->set_velocity(params_.drive_m_s, 0.0);
  driving_ = true;
}

void RobotLink::service() { driver_->poll(std::chrono::milliseconds(0)); }

bool RobotLink::panic_stop(double near_view_m) {
  if (stops_sent_ > 0 && !driving_) return false;
  const bool estop = pioneer::panic_stop(*driver_, params_.braking, near_view_m);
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

const char* wheel_log_header() noexcept {
  return "frame,time_s,visual_distance_cm,visual_angle_deg,wheel_x_cm,wheel_y_cm,wheel_yaw_deg,wheel_distance_cm,"
         "wheel_vel_cm_s,commanded_forward";
}

std::string format_wheel_log_row(std::int64_t frame, double time_s, double visual_distance_m, double visual_turn_rad,
                                 const RobotState& wheel, bool commanded_forward) {
  constexpr double kDeg = 180.0 / std::numbers::pi;
  return fmt::format("{},{:.6f},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f},{:d}", frame, time_s,
                     visual_distance_m * 100.0, visual_turn_rad * kDeg, wheel.pose.x_m * 100.0, wheel.pose.y_m * 100.0,
                     wheel.pose.yaw_rad * kDeg, wheel.distance_m * 100.0, wheel.vel_m_s * 100.0, commanded_forward);
}

std::string RobotLink::log_row(std::int64_t frame, double time_s, const VOdometry& visual) const {
  return format_wheel_log_row(frame, time_s, visual.distance_m(), visual.turn_rad(), state(), commanded_forward());
}

}  // namespace mvnav::pioneer
