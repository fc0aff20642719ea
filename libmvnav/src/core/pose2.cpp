#include "mvnav/pose2.hpp"

#include <cmath>
#include <numbers>

namespace mvnav {

Eigen::Vector2d Pose2::transform(const Eigen::Vector2d& p_body) const noexcept {
  const double c = std::cos(yaw_rad);
  const double s = std::sin(yaw_rad);
  return {x_m + c * p_body.x() - s * p_body.y(), y_m + s * p_body.x() + c * p_body.y()};
}

Pose2 Pose2::inverse() const noexcept {
  const double c = std::cos(yaw_rad);
  const double s = std::sin(yaw_rad);
  return {-(c * x_m + s * y_m), -(-s * x_m + c * y_m), wrap_angle_rad(-yaw_rad)};
}

Pose2 compose(const Pose2& a, const Pose2& b) noexcept {
  const Eigen::Vector2d t = a.transform({b.x_m, b.y_m});
  return {t.x(), t.y(), wrap_angle_rad(a.yaw_rad + b.yaw_rad)};
}

double wrap_angle_rad(double a) noexcept {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  a = std::fmod(a, kTwoPi);
  if (a <= -std::numbers::pi) a += kTwoPi;
  if (a > std::numbers::pi) a -= kTwoPi;
  return a;
}

}  // namespace mvnav
