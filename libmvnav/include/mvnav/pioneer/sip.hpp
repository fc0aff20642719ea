#pragma once
/// @file sip.hpp  What the robot sends: the SYNC2 identity, the conversion factors its
/// subclass implies, the standard Server Information Packet (SIP) decoded by its byte count,
/// and the accumulation of the 15-bit wrapping X/Y counters into a continuous pose.
///
/// Pure: no I/O, no clocks. Reference: pioneer-protocol.md §4.2, §6, §7 (shared spec).
#include "mvnav/export.hpp"
#include "mvnav/pioneer/protocol.hpp"
#include "mvnav/pose2.hpp"

#include <cstdint>
#include <numbers>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace mvnav::pioneer {

/// The robot's answer to SYNC2: three NUL-terminated strings.
struct Identity {
  std::string name;         ///< user-settable robot name, e.g. "MyP2AT"
  std::string robot_class;  ///< "Pioneer"
  std::string subclass;     ///< "p2at", "p2at8", "p2at8+", ...
  friend bool operator==(const Identity&, const Identity&) = default;
};

/// Decodes a SYNC2 reply (type 2). nullopt if the packet is not type 2 or holds fewer than
/// three strings (a missing final NUL is tolerated).
[[nodiscard]] MVNAV_API std::optional<Identity> decode_identity(const Packet& packet);
/// The SYNC2 reply a robot with this identity sends (used by the simulated robot).
[[nodiscard]] MVNAV_API Packet identity_packet(const Identity& identity);

/// Conversion factors of one robot model (ARIA params/<subclass>.p, spec §7).
struct RobotParams {
  std::string subclass;                  ///< lower-case subclass these factors belong to
  double angle_conv_rad = std::numbers::pi / 2048.0;  ///< rad per THPOS unit (2*pi/4096)
  double dist_conv_mm = 1.32;            ///< mm per XPOS/YPOS unit
  double vel_conv_mm_s = 1.0;            ///< mm/s per wheel-velocity unit
  double range_conv_mm = 0.268;          ///< mm per sonar range unit
  double diff_conv_rad_per_mm = 0.0034;  ///< rad/s per mm/s of (right - left) / 2
  double vel2_divisor_mm_s = 20.0;       ///< mm/s per VEL2 unit
  double max_vel_m_s = 1.2;              ///< MaxVelocity
  double max_rot_vel_rad_s = 300.0 * std::numbers::pi / 180.0;  ///< MaxRVelocity, 300 deg/s
};

/// Factors for a reported subclass (case-insensitive): p2at, p2at8, p2at8+ (spec §7).
/// nullopt for a subclass not in the table: the caller must not guess.
[[nodiscard]] MVNAV_API std::optional<RobotParams> params_for_subclass(std::string_view subclass);
/// The subclasses params_for_subclass() knows, comma-separated (for error messages).
[[nodiscard]] MVNAV_API std::string known_subclasses();

/// One sonar reading of a SIP.
struct SonarReading {
  int disc = 0;    ///< 0..31
  int range = 0;   ///< raw units (x RobotParams::range_conv_mm = mm)
  friend bool operator==(const SonarReading&, const SonarReading&) = default;
};

/// A standard SIP (type 0x32/0x33) field by field, raw units (spec §6 table).
struct StandardSip {
  bool moving = false;            ///< type 0x33 (0x32 = stopped)
  std::uint16_t x_raw = 0;        ///< XPOS, 15 valid bits
  std::uint16_t y_raw = 0;        ///< YPOS, 15 valid bits
  std::int16_t heading_raw = 0;   ///< THPOS, 4096 per turn
  std::int16_t left_vel_raw = 0;  ///< L VEL
  std::int16_t right_vel_raw = 0; ///< R VEL
  std::uint8_t battery_dv = 0;    ///< decivolts
  std::uint8_t stall_lo = 0;      ///< bit0 left stall, bits 1-7 rear bumpers
  std::uint8_t stall_hi = 0;      ///< bit0 right stall, bits 1-7 front bumpers
  std::int16_t control_raw = 0;   ///< heading-servo setpoint
  std::uint16_t flags = 0;        ///< bit0 motors enabled, bit1 sonar (P2OS)
  std::uint8_t compass = 0;       ///< 2 degree units, 0 = none
  std::vector<SonarReading> sonar;
  /// GRIP_STATE, ANPORT, ANALOG, DIGIN, DIGOUT and anything after (ARCOS extensions), as
  /// far as the byte count says; empty if the packet ends after the sonar readings.
  Bytes tail;

  [[nodiscard]] bool motors_enabled() const noexcept { return (flags & 1u) != 0; }
  [[nodiscard]] bool left_stalled() const noexcept { return (stall_lo & 1u) != 0; }
  [[nodiscard]] bool right_stalled() const noexcept { return (stall_hi & 1u) != 0; }
  [[nodiscard]] int rear_bumpers() const noexcept { return stall_lo >> 1; }
  [[nodiscard]] int front_bumpers() const noexcept { return stall_hi >> 1; }
  friend bool operator==(const StandardSip&, const StandardSip&) = default;
};

/// Decodes a standard SIP, reading only as far as the packet's own length: nullopt if the
/// type is not 0x32/0x33 or the fixed part (19 data bytes) or the announced sonar readings
/// do not fit.
[[nodiscard]] MVNAV_API std::optional<StandardSip> decode_standard_sip(const Packet& packet);
/// Encodes a standard SIP (the inverse; used by the simulated robot). The tail bytes are
/// written as given; pass 5 zero bytes for a P2OS-style SIP.
[[nodiscard]] MVNAV_API Packet standard_sip_packet(const StandardSip& sip);

/// The robot's state in SI units, from one SIP plus the pose accumulated so far.
struct RobotState {
  Pose2 pose;                      ///< wheel odometry, odometry frame, continuous (no rollover)
  double distance_m = 0.0;         ///< path length from the X/Y increments since the first SIP
  double vel_m_s = 0.0;            ///< (L + R) / 2
  double rot_vel_rad_s = 0.0;      ///< (R - L) / 2 x DiffConvFactor, + = counter-clockwise
  double left_vel_m_s = 0.0;
  double right_vel_m_s = 0.0;
  double battery_v = 0.0;
  bool moving = false;             ///< SIP type 0x33
  bool motors_enabled = false;     ///< FLAGS bit 0
  bool left_stalled = false;
  bool right_stalled = false;
  int front_bumpers = 0;           ///< bit mask
  int rear_bumpers = 0;            ///< bit mask
  std::uint16_t flags = 0;         ///< raw FLAGS
  std::vector<SonarReading> sonar; ///< readings new in this SIP (raw units)
  std::uint64_t sip_count = 0;     ///< SIPs folded in so far
};

/// Folds successive SIPs into a continuous odometry pose: X/Y differences taken modulo
/// 0x8000 (15-bit counters, shorter way round), heading differences modulo 4096. The first
/// SIP gives the starting pose (its absolute counter values); every later one adds its
/// increment, so a robot crossing the 43 m rollover keeps a continuous pose.
///
/// Thread-safety: none.
class MVNAV_API SipOdometry {
 public:
  explicit SipOdometry(RobotParams params = {}) : params_(std::move(params)) {}
  /// Adds one SIP and returns the resulting state.
  const RobotState& update(const StandardSip& sip);
  /// Forget the history: the next SIP starts the pose again from its absolute values.
  void reset() noexcept;
  [[nodiscard]] const RobotState& state() const noexcept { return state_; }
  [[nodiscard]] const RobotParams& params() const noexcept { return params_; }

 private:
  RobotParams params_;
  RobotState state_;
  bool have_last_ = false;
  std::uint16_t last_x_ = 0;
  std::uint16_t last_y_ = 0;
  std::int16_t last_heading_ = 0;
  double heading_rad_ = 0.0;  // unwrapped
};

}  // namespace mvnav::pioneer
