#pragma once
/// @file driver.hpp  A Pioneer 2 session over a SerialPort: SYNC0/1/2 handshake (with
/// recovery from a robot left open by an earlier client), OPEN, ENABLE, velocity commands,
/// keep-alive, STOP/E_STOP, CLOSE; SIPs decoded into a continuous wheel-odometry state.
///
/// Keep-alive design: the driver has no thread. The caller runs poll() regularly (every
/// control cycle; a 10 fps frame loop polls every 100 ms). poll() reads the SIPs that
/// arrived and sends PULSE whenever nothing was sent for `keepalive` (400 ms by default,
/// under ARIA's proven 500 ms), so the robot's 2 s watchdog never fires while the caller is
/// alive. If the caller stalls for more than 2 s the robot's watchdog stops the robot:
/// the safe outcome. A single thread also means a stop is written the moment the caller
/// decides it, with no lock or queue in between, and the driver is deterministic under a
/// virtual clock (tests run the whole session faster than real time).
///
/// Reference: pioneer-protocol.md §4, §5 (shared spec).
#include "mvnav/export.hpp"
#include "mvnav/pioneer/protocol.hpp"
#include "mvnav/pioneer/serial_port.hpp"
#include "mvnav/pioneer/sip.hpp"

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

namespace mvnav::pioneer {

/// Timing and overrides of a PioneerDriver. All durations must be positive.
struct MVNAV_API DriverOptions {
  std::chrono::milliseconds reply_timeout{500};       ///< wait per handshake reply
  int sync_attempts = 4;                              ///< unanswered SYNC0s before giving up
  int stale_recoveries = 3;                           ///< CLOSE-and-retry rounds for a robot left open
  std::chrono::milliseconds first_sip_timeout{1000};  ///< first SIP after OPEN
  std::chrono::milliseconds sip_timeout{1000};        ///< no SIP for this long = link lost
  std::chrono::milliseconds keepalive{400};           ///< PULSE if nothing sent for this long (<= 500)
  /// Conversion factors to use instead of the subclass table (a robot reporting an
  /// unknown subclass is refused unless this is set).
  std::optional<RobotParams> params;
  /// Monotonic clock; empty = std::chrono::steady_clock::now. Tests pass a virtual clock.
  std::function<std::chrono::steady_clock::time_point()> clock;
  /// The caller's cancel flag (nullptr = none; e.g. set by a SIGINT handler). connect()
  /// and wait_for_motors() throw mvnav::Interrupted within 50 ms once it is true: they
  /// wait seconds for a silent robot, before it moves. Stops, poll() and
  /// wait_until_stopped() ignore it, so a stop sequence always runs. Must outlive the driver.
  const std::atomic<bool>* interrupt = nullptr;

  /// Throws mvnav::ConfigError naming the field if a value is out of range.
  void validate() const;
};

/// What the driver counted during the session.
struct DriverStats {
  std::uint64_t sips = 0;                ///< standard SIPs decoded
  std::uint64_t other_packets = 0;       ///< packets of other types (ignored)
  std::uint64_t bad_sips = 0;            ///< SIP packets too short for their sonar count
  std::uint64_t pulses = 0;              ///< keep-alive PULSEs sent
  std::uint64_t commands = 0;            ///< packets written in total
  std::uint64_t stale_sessions_closed = 0;
  std::uint64_t sync_retries = 0;
  ParserStats parser;                    ///< bad checksums, skipped garbage
};

/// One session with one robot. Not copyable; borrows the port (which must outlive it).
///
/// Thread-safety: none; call everything from one thread.
class MVNAV_API PioneerDriver {
 public:
  using Clock = std::chrono::steady_clock;

  /// Throws mvnav::ConfigError if `options` is invalid. Sends nothing yet.
  explicit PioneerDriver(SerialPort& port, DriverOptions options = {});
  /// Best effort: if a session is open, sends STOP and CLOSE, ignoring errors.
  ~PioneerDriver();
  PioneerDriver(const PioneerDriver&) = delete;
  PioneerDriver& operator=(const PioneerDriver&) = delete;

  /// Handshake (recovering a stale open session by CLOSE + retry), picks the conversion
  /// factors from the reported subclass, sends OPEN and PULSE and waits for the first SIP.
  /// Motors stay disabled (the robot disables them on OPEN).
  /// Throws TimeoutError (naming the device and what was waited for) if the robot never
  /// answers, SerialError on port failure, mvnav::FormatError for an unknown subclass,
  /// mvnav::Interrupted (DriverOptions::interrupt).
  const Identity& connect();
  /// ENABLE 1 / ENABLE 0. Precondition: connected.
  void enable_motors(bool on = true);
  /// Polls until FLAGS bit 0 equals `enabled` or `timeout` passes; returns whether it did.
  /// Throws mvnav::Interrupted (DriverOptions::interrupt).
  bool wait_for_motors(bool enabled, std::chrono::milliseconds timeout);
  /// VEL (mm/s) + RVEL (deg/s), rounded to the protocol's integer units and clamped to
  /// the model's MaxVelocity / MaxRVelocity. @param v_m_s forward, @param w_rad_s
  /// counter-clockwise. Throws mvnav::ConfigError for a non-finite value.
  void set_velocity(double v_m_s, double w_rad_s);
  /// VEL2: independent wheel speeds in Vel2Divisor (20 mm/s) steps, clamped to +-127 steps.
  void set_wheel_velocities(double left_m_s, double right_m_s);
  /// STOP: decelerate translation and rotation to zero within the robot's limits.
  void stop();
  /// E_STOP: stop at once, ignoring deceleration limits.
  void emergency_stop();
  /// Sends STOP, swallowing any error; true if the bytes were written. For error paths.
  bool try_stop() noexcept;
  /// Polls until the robot reports both wheels at 0 or `timeout` passes; returns whether it did.
  bool wait_until_stopped(std::chrono::milliseconds timeout);
  /// SETO: resets the robot's odometry origin; the accumulated pose restarts at the next SIP.
  void reset_odometry();
  /// STOP then CLOSE; the robot returns to its wait state. No-op if not open.
  void close();

  /// Reads SIPs for up to `wait` (returns as soon as at least one SIP arrived and nothing
  /// more is pending) and sends PULSE when due. Returns the number of SIPs decoded.
  /// Throws TimeoutError if no SIP arrived for `sip_timeout` (link lost), SerialError if the
  /// port fails or the robot reports a reset. Precondition: connected.
  int poll(std::chrono::milliseconds wait);

  [[nodiscard]] bool is_open() const noexcept { return open_; }
  [[nodiscard]] const Identity& identity() const noexcept { return identity_; }
  [[nodiscard]] const RobotParams& params() const noexcept { return odometry_.params(); }
  /// The state from the last SIP (wheel odometry pose, velocities, battery, flags, sonar).
  [[nodiscard]] const RobotState& state() const noexcept { return odometry_.state(); }
  /// The last SIP as decoded, raw units.
  [[nodiscard]] const StandardSip& last_sip() const noexcept { return last_sip_; }
  [[nodiscard]] DriverStats stats() const noexcept;
  /// Seconds of the driver's clock since connect() returned (0 before).
  [[nodiscard]] double session_time_s() const;

 private:
  Clock::time_point now() const;
  void send(const Bytes& packet);
  std::optional<Packet> wait_packet(Clock::time_point deadline);
  /// The longest single wait for an interruptible call; throws Interrupted when raised.
  std::chrono::milliseconds interruptible_wait(std::chrono::milliseconds wait) const;
  void discard_input_for(std::chrono::milliseconds span);
  bool handle(const Packet& packet);  // true for a decoded SIP
  void keepalive();
  void require_open(const char* what) const;

  SerialPort& port_;
  DriverOptions options_;
  PacketParser parser_;
  SipOdometry odometry_;
  StandardSip last_sip_;
  Identity identity_;
  DriverStats stats_;
  bool open_ = false;
  Clock::time_point last_send_{};
  Clock::time_point last_sip_time_{};
  Clock::time_point session_start_{};
};

}  // namespace mvnav::pioneer
