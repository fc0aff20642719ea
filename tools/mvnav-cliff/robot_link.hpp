#pragma once
/// @file robot_link.hpp  mvnav-cliff's optional Pioneer link (--pioneer DEV): connect,
/// enable, drive forward at --drive-cm-s, keep the link alive every frame, and stop the
/// robot within the frame that raises PANIC. The robot is always stopped on the way out
/// (PANIC, end of input, Ctrl-C, any error), and a lost link is an error, never "clear".
#include "mvnav/pioneer/driver.hpp"
#include "mvnav/pioneer/serial_port.hpp"

#include <CLI/CLI.hpp>

#include <atomic>
#include <memory>
#include <optional>
#include <ostream>
#include <string>

namespace mvnav::tools {

/// Flags of the Pioneer link (group "Robot").
struct RobotFlags {
  std::string port;                 ///< --pioneer DEV; empty = no robot
  int baud = 9600;                  ///< --pioneer-baud
  double drive_cm_s = 0.0;          ///< --drive-cm-s: forward speed while CLEAR (0 = do not drive)
  std::string panic_stop = "auto";  ///< --panic-stop auto|stop|estop
  double decel_mm_s2 = 300.0;       ///< --decel-mm-s2: the robot's STOP deceleration (P2OS default)
  double latency_s = 0.15;          ///< camera + processing latency assumed by --panic-stop auto
  std::string wheel_log;            ///< --wheel-log FILE: wheel vs visual odometry per frame

  [[nodiscard]] bool enabled() const noexcept { return !port.empty(); }
};

/// Adds --pioneer, --pioneer-baud, --drive-cm-s, --panic-stop, --decel-mm-s2, --wheel-log.
void add_robot_flags(CLI::App& app, RobotFlags& flags);

/// One session with the robot for the length of a mvnav-cliff run.
class RobotLink {
 public:
  /// Opens the port, runs the handshake and (when driving) enables the motors. Throws
  /// mvnav::pioneer::SerialError / TimeoutError naming the device, mvnav::Interrupted once
  /// `interrupt` (may be nullptr; must outlive the link) is raised during the handshake.
  explicit RobotLink(const RobotFlags& flags, const std::atomic<bool>* interrupt = nullptr);
  /// Stops the robot (best effort) and closes the session.
  ~RobotLink();
  RobotLink(const RobotLink&) = delete;
  RobotLink& operator=(const RobotLink&) = delete;

  /// "MyP2AT (Pioneer p2at) on /dev/ttyS0".
  [[nodiscard]] std::string describe() const;
  /// Sends the forward velocity (no-op when --drive-cm-s is 0).
  void start_driving();
  /// Once per frame: reads the SIPs that arrived and keeps the link alive. Throws when the
  /// link is lost (the caller then reports PANIC and exits non-zero; the destructor still
  /// tries to stop the robot).
  void service();
  /// The robot is commanded forward and its wheels report at least half the commanded
  /// speed (the detector then treats missing data as danger). While it speeds up from
  /// standstill the camera still sees a still floor, which must not read as a cliff; the
  /// detector judges those frames by their odometry class alone.
  [[nodiscard]] bool commanded_forward() const noexcept {
    return driving_ && driver_->state().vel_m_s >= 0.5 * flags_.drive_cm_s / 100.0;
  }
  /// STOP or E_STOP, at once (--panic-stop; auto: E_STOP when braking from the current
  /// wheel speed, v * latency + v^2 / (2 decel), would not end `margin_m` short of
  /// `near_view_m`, the nearest floor the camera sees, else STOP). Idempotent.
  /// @return true if E_STOP was sent.
  bool panic_stop(double near_view_m, double margin_m = 0.10);
  /// STOP now (Ctrl-C, end of run), best effort; no-op when already stopped.
  void stop() noexcept;
  /// The robot's wheel odometry (from its SIPs).
  [[nodiscard]] const pioneer::RobotState& state() const noexcept { return driver_->state(); }
  /// Stop commands sent so far.
  [[nodiscard]] int stops_sent() const noexcept { return stops_sent_; }

 private:
  RobotFlags flags_;
  std::unique_ptr<pioneer::PosixSerialPort> port_;
  std::unique_ptr<pioneer::PioneerDriver> driver_;
  bool driving_ = false;
  int stops_sent_ = 0;
};

/// Writes the per-frame wheel vs visual odometry CSV (--wheel-log).
void write_wheel_log_header(std::ostream& os);
void write_wheel_log_row(std::ostream& os, std::int64_t frame, double time_s, double visual_distance_m,
                         double visual_turn_rad, const pioneer::RobotState& wheel, bool commanded_forward);

}  // namespace mvnav::tools
