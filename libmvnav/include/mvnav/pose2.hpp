#pragma once
/// @file pose2.hpp  A planar pose (ROS REP-103: x forward, y left, yaw counter-clockwise).
#include "mvnav/export.hpp"

#include <Eigen/Core>

namespace mvnav {

/// Planar rigid pose, metres and radians: T_world_body as (x, y, yaw).
struct MVNAV_API Pose2 {
  double x_m = 0.0;
  double y_m = 0.0;
  double yaw_rad = 0.0;

  /// Maps a point from the body frame into the world frame.
  [[nodiscard]] Eigen::Vector2d transform(const Eigen::Vector2d& p_body) const noexcept;
  /// The inverse pose, T_body_world.
  [[nodiscard]] Pose2 inverse() const noexcept;

  friend bool operator==(const Pose2&, const Pose2&) = default;
};

/// Composition a * b (apply b in a's frame): T_w_c = T_w_b * T_b_c. Yaw is wrapped to (-pi, pi].
[[nodiscard]] MVNAV_API Pose2 compose(const Pose2& a, const Pose2& b) noexcept;

/// Wraps an angle to (-pi, pi].
[[nodiscard]] MVNAV_API double wrap_angle_rad(double a) noexcept;

}  // namespace mvnav
