#pragma once
/// @file closed_loop.hpp  The closed loop in simulation, in process and on a virtual clock
/// (issue 5, part 5): a simulated Pioneer 2AT (mvnav::pioneer::SimRobot) driven through the
/// full serial protocol (SimRobotPort + PioneerDriver), a camera rendered from the robot's
/// TRUE pose each frame (mvnav::sim::FloorRenderer + Sensor), the live encode path
/// (av::MvEncoder, mpeg4), the odometry (the thesis' VOdometryEstimator, or the planar
/// estimate with ClosedLoopConfig::planar) and the precipice detector (PrecipiceDetector). Detection, latency, the serial link and
/// braking are exercised together. Test/bench support only (links sim, av and pioneer;
/// mvnav::sim itself does not depend on mvnav::pioneer).
///
/// The controller (what a `mvnav-cliff --pioneer` would do):
///  1. connect (SYNC0/1/2, OPEN), ENABLE, wait for the motors; frame 0 is captured on the
///     first 100 ms tick of the robot clock after that;
///  2. stands still for `still_s` (the detector sees still frames first), then sends
///     VEL `speed_m_s` once; the robot ramps up at its acceleration (300 mm/s^2);
///  3. per frame k at t_k = t_0 + k / fps: polls the driver until the robot clock reaches
///     t_k (SIPs read, PULSE when due), renders from robot.true_pose(), encodes, estimates,
///     detects;
///  4. latency model: the decision about frame k is taken `latency_s` after its capture
///     (default 150 ms = one frame period of camera exposure, readout and transfer at
///     10 fps + 50 ms for encode, decode, odometry, detection and the serial write; the
///     measured processing time of the same steps is reported next to it, see
///     ClosedLoopResult::processing_ms_*). On PANIC the driver is polled on to
///     t_k + latency_s and STOP (or E_STOP, `stop_command`) goes out through the driver at
///     once; no more frames are processed (the stop is latched);
///  5. the robot decelerates at its configured decel; the loop polls until the robot is at
///     rest (true speed 0 and a SIP that says so), then CLOSEs.
/// Without an edge (EdgeScenario::kNone) the controller stops normally after
/// `edge_free_distance_m` of true travel: every PANIC there is false.
///
/// Distances are signed perpendicular distances to the edge line, positive while the edge
/// is ahead: "camera" is the camera's foot point (the thesis reported camera-to-edge),
/// "front" is the nearer front corner of the Pioneer 2AT body (ARIA p2at.p:
/// RobotLengthFront 313 mm, RobotWidth 505 mm), 27 mm behind the camera's foot point.
#include "mvnav/pioneer/driver.hpp"
#include "mvnav/pioneer/sim_robot.hpp"
#include "mvnav/pose2.hpp"
#include "mvnav/precipice.hpp"
#include "mvnav/sim/renderer.hpp"
#include "mvnav/sim/sensor.hpp"

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace mvnav::loop {

/// What lies beyond the edge ahead.
enum class EdgeScenario : std::uint8_t {
  kNone,       ///< no edge: an edge-free run
  kStairwell,  ///< a lower floor 150 cm down, same surface at 60 % brightness
  kPaper,      ///< white paper at floor level (the thesis' simulated precipice)
  kStep,       ///< a single stair step, 18 cm down, 90 % brightness
};
/// "none", "stairwell", "paper", "step18".
[[nodiscard]] std::string_view to_string(EdgeScenario e) noexcept;

/// How the controller stops on PANIC.
enum class StopCommand : std::uint8_t {
  kStop,   ///< STOP: decelerate within the robot's TransDecel
  kEStop,  ///< E_STOP: at once, ignoring the limits
  /// STOP when its braking distance from the speed the last SIP reported,
  /// v x latency_s + v^2 / (2 x TransDecel), fits within the camera's nearest view (the floor
  /// distance of the bottom image row from the camera's foot point, 52 cm for the thesis rig)
  /// less `auto_margin_m`; else E_STOP. PANIC comes when the edge reaches the PANIC band at
  /// the bottom of the image, so a gentle stop that needs more than that cannot be safe.
  kAuto,
};

/// Pioneer 2AT body, ARIA params/p2at.p: RobotLengthFront 313 mm, RobotWidth 505 mm.
inline constexpr double kP2atFrontM = 0.313;
inline constexpr double kP2atHalfWidthM = 0.2525;

/// One closed-loop run. Defaults: the thesis camera at 320x240 and 10 fps, the brick floor,
/// sensor noise 1.5 grey levels, a stairwell 120 cm ahead of the camera's foot point, head on.
struct ClosedLoopConfig {
  double speed_m_s = 0.30;            ///< commanded forward speed (0, 1.2]
  /// Commanded turn rate sent with the speed (VEL and RVEL), rad/s, counter-clockwise
  /// positive: an arc of radius speed / turn once both are reached (0: straight).
  double turn_rad_s = 0.0;
  /// The odometry that feeds the detector: the planar estimate (to_odometry_step; pair it
  /// with PrecipiceParams::planar(), as mvnav-cliff does) or the thesis classifier.
  bool planar = false;
  EdgeScenario edge = EdgeScenario::kStairwell;
  double edge_distance_m = 1.20;      ///< camera foot point to the edge line at the start, m (> 0)
  double edge_angle_rad = 0.0;        ///< edge normal from the start heading (0 = head on)
  double edge_free_distance_m = 1.2;  ///< kNone: true travel before the normal stop, m
  /// kNone: keep processing frames through the normal stop (STOP at the robot's TransDecel)
  /// until the robot has been at rest this long, s; every PANIC meanwhile is false. 0: the
  /// run ends with the stop command.
  double observe_stop_s = 0.0;
  double still_s = 0.5;               ///< standing still before VEL, s (>= 0)
  double latency_s = 0.150;           ///< capture of the PANIC frame -> stop command, s (>= 0)
  double frame_age_s = 0.100;         ///< frame age handed to the detector (capture + transfer), s
  StopCommand stop_command = StopCommand::kAuto;
  double auto_margin_m = 0.10;        ///< kAuto: safety margin, m (>= 0)
  double fps = 10.0;
  CameraSetup camera{};               ///< thesis rig, 320x240
  sim::SensorParams sensor{.noise_sigma_levels = 1.5};
  /// The floor; null = the brick texture (examples/data/brick.png, 2 mm texels), placed at a
  /// position and heading drawn from `seed` (different floor patch per seed).
  std::shared_ptr<const sim::Surface> surface{};
  std::uint64_t seed = 1;
  PrecipiceParams precipice{};        ///< detector defaults
  /// Robot model; defaults = SimRobotOptions (accel / decel 300 mm/s^2, SIP every 100 ms).
  pioneer::SimRobotOptions robot{};
  /// Give up (stop normally) after this long of commanded driving without a PANIC, s.
  double max_drive_s = 30.0;
  /// Keep the per-frame records (ClosedLoopResult::frames).
  bool record_frames = true;

  /// Throws mvnav::ConfigError naming the field.
  void validate() const;
};

/// One processed frame.
struct LoopFrame {
  std::int64_t frame = 0;
  double time_s = 0.0;            ///< capture time on the robot clock, s
  Pose2 true_pose{};              ///< rotation centre, start frame
  double true_vel_m_s = 0.0;
  double commanded_vel_m_s = 0.0; ///< last VEL the controller sent
  double sip_vel_m_s = 0.0;       ///< velocity the last SIP reported
  double camera_edge_m = 0.0;     ///< NaN without an edge
  CliffState state = CliffState::kClear;
  bool panic = false;
  DangerReason reason = DangerReason::kNone;
  double processing_ms = 0.0;     ///< wall time of encode + odometry + detection
};

/// What happened.
struct ClosedLoopResult {
  bool panicked = false;          ///< PANIC raised (and the stop sent)
  DangerReason panic_reason = DangerReason::kNone;
  std::int64_t panic_frame = -1;
  double panic_time_s = 0.0;      ///< capture time of the PANIC frame (robot clock), s
  double panic_speed_m_s = 0.0;   ///< true speed at that capture
  double camera_edge_at_panic_m = 0.0;  ///< camera foot point to edge at the PANIC frame's capture
  bool estop_sent = false;        ///< the PANIC stop was E_STOP (else STOP)
  double stop_sent_time_s = 0.0;  ///< when the stop went out (robot clock), s
  double camera_edge_at_stop_sent_m = 0.0;
  bool stopped = false;           ///< the robot came to rest
  double standstill_time_s = 0.0;
  double camera_edge_at_standstill_m = 0.0;  ///< NaN without an edge
  double front_edge_at_standstill_m = 0.0;   ///< nearer front corner of the body; NaN without an edge
  double min_camera_edge_m = 0.0;  ///< smallest camera-to-edge distance seen at any poll
  bool camera_crossed = false;     ///< the camera's foot point passed the edge line at some time
  bool front_crossed = false;      ///< a front corner of the body passed it
  Pose2 final_pose{};              ///< true pose at rest
  double distance_m = 0.0;         ///< true path length
  std::int64_t frames = 0;         ///< frames processed
  int false_panic_frames = 0;      ///< kNone: PANIC frames (every one false)
  double processing_ms_mean = 0.0; ///< measured encode + odometry + detection per frame
  double processing_ms_max = 0.0;
  /// STOP/E_STOP commands the robot had received before the controller's CLOSE (whose own
  /// STOP is not counted): 1 after a PANIC stop or the normal end of an edge-free run.
  std::uint64_t robot_stops_before_close = 0;
  bool robot_at_rest_before_close = false;  ///< true speed 0 then
  pioneer::SimStats robot_stats{}; ///< what the robot saw by the end (CLOSE's STOP included)
  pioneer::DriverStats driver_stats{};
  std::vector<LoopFrame> frames_log{};  ///< per frame, when record_frames
};

/// Runs one closed loop (deterministic for a given config: virtual time, seeded noise; only
/// the measured processing times vary). Throws ConfigError for a bad config and the
/// driver's errors (SerialError/TimeoutError) if the session fails.
[[nodiscard]] ClosedLoopResult run_closed_loop(const ClosedLoopConfig& config);

/// Puts the edge of an arc approach into `c`: perpendicular to the heading where the rotation
/// centre has driven `path_m` from rest at (c.speed_m_s, c.turn_rad_s), each ramping at the
/// robot's default acceleration (SimRobotOptions), so the arc meets it head on.
void place_arc_edge(ClosedLoopConfig& c, double path_m);

/// The brick floor of the benches (examples/data/brick.png, 2 mm texels), loaded once.
[[nodiscard]] std::shared_ptr<const sim::Surface> brick_floor();

/// `inner` moved and turned under the robot: start-frame point p samples inner at
/// R(yaw) p + (x, y). Gives every seed its own patch of the same floor.
[[nodiscard]] std::shared_ptr<const sim::Surface> moved_surface(std::shared_ptr<const sim::Surface> inner, double x_m,
                                                                double y_m, double yaw_rad);

}  // namespace mvnav::loop
