#pragma once
/// @file sim_robot.hpp  A simulated Pioneer 2AT controller (pioneer-protocol.md §10): the
/// session state machine, a SIP every cycle while open, motors disabled until ENABLE,
/// acceleration limits, the 2 s watchdog, pose integration with optional wheel-encoder
/// error, and fault injection. Plus SimRobotPort, a SerialPort that connects a driver to a
/// SimRobot in-process on a virtual clock (a whole session runs faster than real time).
///
/// SimRobot does no I/O and reads no clock: time only moves in advance(). The pty tool
/// mvnav-pioneer-sim serves it on a pseudo-terminal in real time. For a closed-loop
/// simulation, advance() the robot to each frame time and render from true_pose().
#include "mvnav/export.hpp"
#include "mvnav/pioneer/protocol.hpp"
#include "mvnav/pioneer/serial_port.hpp"
#include "mvnav/pioneer/sip.hpp"
#include "mvnav/pose2.hpp"

#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <string>
#include <vector>

namespace mvnav::pioneer {

/// Faults the simulated robot can inject into what it sends.
struct SimFaults {
  int bad_checksum_every = 0;     ///< every Nth SIP has a corrupted checksum (0 = never)
  bool split_packets = false;     ///< every packet leaves in two chunks (split point varies)
  int leading_garbage_bytes = 0;  ///< random bytes before every packet
  bool stale_open = false;        ///< starts OPEN and streaming, as if a client had left it open
  bool silent = false;            ///< never answers anything (a dead robot / wrong port)
};

/// Wheel-encoder error: what the reported odometry makes of the true motion.
struct EncoderError {
  double scale = 1.0;              ///< reported distance and turn = true x scale (1.07 = +7 %)
  double drift_rad_per_m = 0.0;    ///< heading error added per metre travelled (+ = ccw)
};

/// Everything a SimRobot is built from. Defaults: a P2OS Pioneer 2AT (ARIA p2at.p limits).
struct MVNAV_API SimRobotOptions {
  Identity identity{"MvnavSim", "Pioneer", "p2at"};
  double sip_cycle_s = 0.1;
  double watchdog_s = 2.0;
  double trans_accel_m_s2 = 0.3;   ///< TransAccel 300 mm/s^2
  double trans_decel_m_s2 = 0.3;   ///< TransDecel 300 mm/s^2
  double rot_accel_rad_s2 = 1.7453292519943295;  ///< RotAccel 100 deg/s^2
  double rot_decel_rad_s2 = 1.7453292519943295;  ///< RotDecel 100 deg/s^2
  double battery_v = 12.8;
  Pose2 start_pose;                ///< true and odometric start pose (x near 43.2 m tests rollover)
  EncoderError encoder;
  SimFaults faults;
  std::uint32_t seed = 1;          ///< for garbage bytes

  /// Throws mvnav::ConfigError naming the field if a value is out of range or the
  /// subclass has no known conversion factors.
  void validate() const;
};

/// Where the simulated controller is in its session (spec §4, §10).
enum class SimSession { kWaitSync0, kWaitSync1, kWaitSync2, kConnected, kOpen };

/// Counters of what the simulated robot saw and did.
struct SimStats {
  std::uint64_t packets_received = 0;   ///< valid packets
  std::uint64_t bad_packets_received = 0;
  std::uint64_t packets_sent = 0;
  std::uint64_t sips_sent = 0;
  std::uint64_t sessions_opened = 0;
  std::uint64_t sessions_closed = 0;
  std::uint64_t watchdog_trips = 0;
  std::uint64_t stops = 0;              ///< STOP and E_STOP commands
  double longest_silence_s = 0.0;       ///< longest gap between valid packets while open
};

/// The simulated controller. Thread-safety: none.
class MVNAV_API SimRobot {
 public:
  /// Throws mvnav::ConfigError if `options` is invalid.
  explicit SimRobot(SimRobotOptions options = {});

  /// Bytes from the host (any split; garbage and bad checksums are dropped silently).
  /// Commands take effect at the current simulated time.
  void receive(std::span<const std::uint8_t> bytes);
  /// Moves simulated time on by `dt_s` >= 0: accelerations, pose, watchdog, SIP timer.
  void advance(double dt_s);
  /// Output chunks written since the last call, in order (a split packet is two chunks).
  [[nodiscard]] std::vector<Bytes> take_output();
  [[nodiscard]] bool has_output() const noexcept { return !output_.empty(); }

  [[nodiscard]] double time_s() const noexcept { return time_s_; }
  [[nodiscard]] SimSession session() const noexcept { return session_; }
  [[nodiscard]] bool motors_enabled() const noexcept { return motors_enabled_; }
  [[nodiscard]] bool watchdog_tripped() const noexcept { return watchdog_tripped_; }
  /// The true pose in the start frame (start_pose at time 0), for rendering.
  [[nodiscard]] const Pose2& true_pose() const noexcept { return true_pose_; }
  /// The true forward speed (m/s) and yaw rate (rad/s, + = ccw) right now.
  [[nodiscard]] double true_vel_m_s() const noexcept { return vel_m_s_; }
  [[nodiscard]] double true_rot_vel_rad_s() const noexcept { return rot_vel_rad_s_; }
  /// True path length (m) and unwrapped heading change (rad) since the start.
  [[nodiscard]] double true_distance_m() const noexcept { return true_distance_m_; }
  [[nodiscard]] double true_heading_change_rad() const noexcept { return true_heading_change_rad_; }
  /// What the wheel encoders make of the motion (what the SIPs report), odometry frame.
  [[nodiscard]] const Pose2& odometry_pose() const noexcept { return odom_pose_; }
  /// The last commanded setpoints (remembered across a watchdog trip).
  [[nodiscard]] double vel_setpoint_m_s() const noexcept { return vel_set_m_s_; }
  [[nodiscard]] double rot_vel_setpoint_rad_s() const noexcept { return rot_set_rad_s_; }
  [[nodiscard]] const SimStats& stats() const noexcept { return stats_; }
  [[nodiscard]] const SimRobotOptions& options() const noexcept { return options_; }
  [[nodiscard]] const RobotParams& params() const noexcept { return params_; }

 private:
  void handle(const Packet& p);
  void handle_sync(const Packet& p);
  void handle_open(const Packet& p);
  void open_session();
  void close_session();
  /// The working parameters (speed limits, accelerations) back to their defaults: at the
  /// start and when a session closes (spec §4.7).
  void reset_working_params() noexcept;
  void emit(const Packet& p, bool is_sip);
  void send_sip();
  void step(double dt_s);

  SimRobotOptions options_;
  RobotParams params_;
  PacketParser parser_;
  std::deque<Bytes> output_;
  SimStats stats_;
  SimSession session_ = SimSession::kWaitSync0;
  double time_s_ = 0.0;
  double next_sip_s_ = 0.0;
  double last_packet_s_ = 0.0;
  bool motors_enabled_ = false;
  bool sonar_on_ = false;
  bool watchdog_tripped_ = false;
  double vel_set_m_s_ = 0.0;
  double rot_set_rad_s_ = 0.0;
  double vel_m_s_ = 0.0;
  double rot_vel_rad_s_ = 0.0;
  double max_vel_m_s_ = 0.0;
  double max_rot_vel_rad_s_ = 0.0;
  double trans_accel_ = 0.0, trans_decel_ = 0.0, rot_accel_ = 0.0, rot_decel_ = 0.0;
  Pose2 true_pose_;
  Pose2 odom_pose_;
  double odom_heading_rad_ = 0.0;  // unwrapped, for THPOS
  double true_heading_rad_ = 0.0;  // unwrapped
  double true_distance_m_ = 0.0;
  double true_heading_change_rad_ = 0.0;
  std::uint32_t rng_ = 1;
};

/// A SerialPort wired to a SimRobot on a virtual clock: write() hands the bytes to the
/// robot; read() advances the robot in `step` increments until it has output or the
/// timeout has passed in simulated time. Use clock() as DriverOptions::clock.
/// disconnect() makes every later call throw SerialError (a port that disappears).
class MVNAV_API SimRobotPort final : public SerialPort {
 public:
  explicit SimRobotPort(SimRobot& robot, std::chrono::microseconds step = std::chrono::milliseconds(1));
  void write(std::span<const std::uint8_t> bytes) override;
  std::size_t read(std::span<std::uint8_t> buffer, std::chrono::milliseconds timeout) override;
  void flush_input() override;
  [[nodiscard]] std::string name() const override;
  /// The simulated time as a steady_clock time point (robot time 0 = epoch).
  [[nodiscard]] std::chrono::steady_clock::time_point now() const;
  /// A callable for DriverOptions::clock; the port must outlive it.
  [[nodiscard]] std::function<std::chrono::steady_clock::time_point()> clock() const;
  /// Moves simulated time on without reading (a caller doing other work).
  void idle(std::chrono::milliseconds span);
  void disconnect() noexcept { connected_ = false; }
  /// Every byte the host wrote, in order (also after disconnect(): attempted writes).
  [[nodiscard]] const Bytes& written() const noexcept { return written_; }

 private:
  void pull();
  SimRobot& robot_;
  std::chrono::microseconds step_;
  std::deque<Bytes> pending_;
  Bytes written_;
  bool connected_ = true;
};

}  // namespace mvnav::pioneer
