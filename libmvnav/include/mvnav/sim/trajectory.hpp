#pragma once
/// @file trajectory.hpp  The simulated robot's path: segments of constant forward speed
/// and turn rate, with standing still before and after, integrated in closed form.
///
/// Poses are T_start_robot of the rotation centre (x forward, y left at the start, yaw
/// counter-clockwise positive, ROS REP-103). Yaw is continuous: it is *not* wrapped, so a
/// full turn ends at 2*pi. This is the ground truth the simulator reports.
#include "mvnav/export.hpp"
#include "mvnav/pose2.hpp"

#include <cstdint>
#include <span>
#include <vector>

namespace mvnav::sim {

/// One piece of the path: constant velocity for a while.
struct MVNAV_API Segment {
  double v_m_s = 0.0;       ///< forward speed of the rotation centre, m/s (negative = backward)
  double w_rad_s = 0.0;     ///< turn rate, rad/s, counter-clockwise (left) positive
  double duration_s = 0.0;  ///< how long, s (> 0)

  /// Throws ConfigError when a value is not finite or the duration is not positive.
  void validate() const;
  friend bool operator==(const Segment&, const Segment&) = default;
};

/// Exact pose after driving the constant (v, w) arc for dt seconds from `start`.
/// Closed form: x' = x + L cos(yaw + w dt/2), y' = y + L sin(yaw + w dt/2), yaw' = yaw + w dt,
/// chord L = v dt sinc(w dt/2); equal to x + v/w (sin yaw' - sin yaw), y - v/w (cos yaw' - cos yaw)
/// and stable for w -> 0. Yaw is not wrapped.
[[nodiscard]] MVNAV_API Pose2 integrate_arc(const Pose2& start, double v_m_s, double w_rad_s, double dt_s) noexcept;

/// A whole run: still for `still_before_s`, the segments in order, still for `still_after_s`.
/// Immutable once built; safe for concurrent readers.
class MVNAV_API Trajectory {
 public:
  /// An empty trajectory (standing still at the origin, zero duration).
  Trajectory() = default;
  /// Throws ConfigError (naming the segment by its 1-based index) when a segment or a
  /// still time is invalid (still times must be finite and >= 0).
  Trajectory(std::vector<Segment> segments, double still_before_s, double still_after_s);

  [[nodiscard]] std::span<const Segment> segments() const noexcept { return segments_; }
  [[nodiscard]] double still_before_s() const noexcept { return still_before_s_; }
  [[nodiscard]] double still_after_s() const noexcept { return still_after_s_; }
  /// Total time from start to end, s.
  [[nodiscard]] double duration_s() const noexcept { return duration_s_; }
  /// Pose of the rotation centre at time t (t < 0: the start pose; t past the end: the end pose).
  [[nodiscard]] Pose2 pose_at(double t_s) const noexcept;
  /// Commanded (v, w) at time t: zero while standing still. Segment boundaries belong to
  /// the later segment.
  [[nodiscard]] Segment velocity_at(double t_s) const noexcept;
  /// Number of frames at `frame_rate_hz` covering [0, duration] (frame i at i / rate): floor(duration * rate) + 1.
  [[nodiscard]] std::int64_t frame_count(double frame_rate_hz) const noexcept;

 private:
  std::vector<Segment> segments_{};
  std::vector<double> start_time_s_{};  ///< start time of each segment
  std::vector<Pose2> start_pose_{};     ///< pose at the start of each segment
  Pose2 end_pose_{};
  double still_before_s_ = 0.0;
  double still_after_s_ = 0.0;
  double duration_s_ = 0.0;
};

}  // namespace mvnav::sim
