#pragma once
/// @file robot_link.hpp  The robot a precipice watch protects (cliff_watch.hpp), as one
/// Pioneer session for the length of a run: connect and (when it is to drive) enable the
/// motors, drive forward once told to, keep the link alive every frame, and stop the robot
/// within the frame that raises PANIC by the braking rule (braking.hpp). The robot is always
/// stopped on the way out (PANIC, end of input, Ctrl-C, any error), and a lost link is an
/// error, never "clear".
#include "mvnav/cliff_watch.hpp"
#include "mvnav/export.hpp"
#include "mvnav/pioneer/braking.hpp"
#include "mvnav/pioneer/driver.hpp"
#include "mvnav/pioneer/serial_port.hpp"

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

namespace mvnav::pioneer {

struct RobotLinkParams {
  /// Forward speed once start_driving() is called, m/s (0: never driven, only stopped).
  double drive_m_s = 0.0;
  /// How a PANIC stops it.
  BrakingParams braking{};
  /// How long the motors may take to report enabled (when driving).
  std::chrono::milliseconds motors_timeout{2000};
};

/// Not thread-safe; call from the watch's thread.
class MVNAV_API RobotLink final : public WatchedRobot {
 public:
  /// Runs the handshake on `port` and, when driving, enables the motors. Throws as
  /// PioneerDriver::connect (SerialError / TimeoutError naming the device, mvnav::Interrupted
  /// through DriverOptions::interrupt), and SerialError when the motors do not report enabled.
  RobotLink(std::unique_ptr<SerialPort> port, const RobotLinkParams& params, DriverOptions options = {});
  /// Opens `device` (PosixSerialPort at `baud`), then as above.
  RobotLink(const std::string& device, int baud, const RobotLinkParams& params, DriverOptions options = {});
  /// Stops the robot (best effort) and closes the session.
  ~RobotLink() override;
  RobotLink(const RobotLink&) = delete;
  RobotLink& operator=(const RobotLink&) = delete;

  /// "MyP2AT (Pioneer p2at) on /dev/ttyS0".
  [[nodiscard]] std::string describe() const;
  /// Sends the forward velocity (no-op when drive_m_s is 0).
  void start_driving() override;
  /// Reads the SIPs that arrived and keeps the link alive. Throws when the link is lost (the
  /// destructor still tries to stop the robot).
  void service() override;
  /// Commanded forward and the wheels report at least half the commanded speed. While it
  /// speeds up from standstill the camera still sees a still floor, which must not read as
  /// a cliff; the detector judges those frames by their odometry class alone.
  [[nodiscard]] bool commanded_forward() const override {
    return driving_ && driver_->state().vel_m_s >= 0.5 * params_.drive_m_s;
  }
  /// STOP or E_STOP at once by the braking rule (from the last reported wheel speed);
  /// idempotent: false without a command once stopped. @return true if E_STOP was sent.
  bool panic_stop(double near_view_m) override;
  /// STOP now (Ctrl-C, end of run), best effort; no-op when already stopped.
  void stop() noexcept override;
  /// format_wheel_log_row() of this robot.
  [[nodiscard]] std::string log_row(std::int64_t frame, double time_s, const VOdometry& visual) const override;
  /// The robot's wheel odometry (from its SIPs).
  [[nodiscard]] const RobotState& state() const noexcept { return driver_->state(); }
  /// Stop commands sent so far.
  [[nodiscard]] int stops_sent() const noexcept { return stops_sent_; }
  [[nodiscard]] const RobotLinkParams& params() const noexcept { return params_; }

 private:
  RobotLinkParams params_;
  std::unique_ptr<SerialPort> port_;
  std::unique_ptr<PioneerDriver> driver_;
  bool driving_ = false;
  int stops_sent_ = 0;
};

/// The wheel log of a watched run (mvnav-cliff --wheel-log): per frame, the wheel-encoder
/// odometry next to the visual one. The header, no line end.
[[nodiscard]] MVNAV_API const char* wheel_log_header() noexcept;
/// One row, no line end: cm, degrees and cm/s with 3 decimals, time with 6.
[[nodiscard]] MVNAV_API std::string format_wheel_log_row(std::int64_t frame, double time_s, double visual_distance_m,
                                               double visual_turn_rad, const RobotState& wheel,
                                               bool commanded_forward);


}  // namespace mvnav::pioneer
