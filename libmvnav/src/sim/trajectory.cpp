#include "mvnav/sim/trajectory.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace mvnav::sim {

void Segment::validate() const {
  if (!std::isfinite(v_m_s)) throw ConfigError(fmt::format("segment: speed must be a finite number, got {}", v_m_s));
  if (!std::isfinite(w_rad_s))
    throw ConfigError(fmt::format("segment: turn rate must be a finite number, got {}", w_rad_s));
  if (!(duration_s > 0.0) || !std::isfinite(duration_s))
    throw ConfigError(fmt::format("segment: duration must be a positive number of seconds, got {}", duration_s));
}

Pose2 integrate_arc(const Pose2& start, double v_m_s, double w_rad_s, double dt_s) noexcept {
  const double half = 0.5 * w_rad_s * dt_s;
  // sin(h)/h, with its Taylor series near 0 (relative error < 1e-16 for |h| < 1e-4).
  const double sinc = std::abs(half) < 1e-4 ? 1.0 - half * half / 6.0 : std::sin(half) / half;
  const double chord = v_m_s * dt_s * sinc;
  const double mid = start.yaw_rad + half;
  return {start.x_m + chord * std::cos(mid), start.y_m + chord * std::sin(mid), start.yaw_rad + w_rad_s * dt_s};
}

Trajectory::Trajectory(std::vector<Segment> segments, double still_before_s, double still_after_s)
    : segments_(std::move(segments)), still_before_s_(still_before_s), still_after_s_(still_after_s) {
  if (!(still_before_s >= 0.0) || !std::isfinite(still_before_s))
    throw ConfigError(fmt::format("trajectory: still time before must be >= 0 s, got {}", still_before_s));
  if (!(still_after_s >= 0.0) || !std::isfinite(still_after_s))
    throw ConfigError(fmt::format("trajectory: still time after must be >= 0 s, got {}", still_after_s));
  double t = still_before_s_;
  Pose2 pose{};
  for (std::size_t i = 0; i < segments_.size(); ++i) {
    try {
      segments_[i].validate();
    } catch (const ConfigError& e) {
      throw ConfigError(fmt::format("trajectory segment {}: {}", i + 1, e.what()));
    }
    start_time_s_.push_back(t);
    start_pose_.push_back(pose);
    pose = integrate_arc(pose, segments_[i].v_m_s, segments_[i].w_rad_s, segments_[i].duration_s);
    t += segments_[i].duration_s;
  }
  end_pose_ = pose;
  duration_s_ = t + still_after_s_;
}

Pose2 Trajectory::pose_at(double t_s) const noexcept {
  if (segments_.empty() || !(t_s > start_time_s_.front())) return segments_.empty() ? end_pose_ : start_pose_.front();
  // Last segment starting before t.
  const auto it = std::upper_bound(start_time_s_.begin(), start_time_s_.end(), t_s);
  const auto i = static_cast<std::size_t>(it - start_time_s_.begin()) - 1;
  const Segment& s = segments_[i];
  const double dt = std::min(t_s - start_time_s_[i], s.duration_s);
  if (dt >= s.duration_s) return i + 1 < segments_.size() ? start_pose_[i + 1] : end_pose_;
  return integrate_arc(start_pose_[i], s.v_m_s, s.w_rad_s, dt);
}

Segment Trajectory::velocity_at(double t_s) const noexcept {
  if (segments_.empty() || t_s < start_time_s_.front()) return {};
  const auto it = std::upper_bound(start_time_s_.begin(), start_time_s_.end(), t_s);
  const auto i = static_cast<std::size_t>(it - start_time_s_.begin()) - 1;
  if (t_s >= start_time_s_[i] + segments_[i].duration_s) return {};
  return segments_[i];
}

std::int64_t Trajectory::frame_count(double frame_rate_hz) const noexcept {
  if (!(frame_rate_hz > 0.0)) return 0;
  // The small tolerance keeps 3.0 s at 10 fps from losing its last frame to rounding.
  return static_cast<std::int64_t>(std::floor(duration_s_ * frame_rate_hz + 1e-9)) + 1;
}

}  // namespace mvnav::sim
