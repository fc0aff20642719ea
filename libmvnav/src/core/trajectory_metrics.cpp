#include "mvnav/trajectory_metrics.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace mvnav {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kRadToDeg = 180.0 / std::numbers::pi;

void check_finite(std::span<const Pose2> poses, const char* name) {
  for (std::size_t k = 0; k < poses.size(); ++k) {
    const Pose2& p = poses[k];
    if (!std::isfinite(p.x_m) || !std::isfinite(p.y_m) || !std::isfinite(p.yaw_rad))
      throw ConfigError(fmt::format("trajectory metrics: {}[{}] is not finite (x_m {}, y_m {}, yaw_rad {})",
                                    name, k, p.x_m, p.y_m, p.yaw_rad));
  }
}

void check_pair(std::span<const Pose2> estimate, std::span<const Pose2> reference) {
  if (estimate.empty() || reference.empty())
    throw ConfigError(fmt::format(
        "trajectory metrics: estimate and reference must not be empty (estimate has {} poses, reference {})",
        estimate.size(), reference.size()));
  if (estimate.size() != reference.size())
    throw ConfigError(fmt::format(
        "trajectory metrics: estimate and reference must have the same length (time-associated poses), "
        "got estimate {} and reference {} poses",
        estimate.size(), reference.size()));
  check_finite(estimate, "estimate");
  check_finite(reference, "reference");
}

void check_delta(double delta_m) {
  if (!std::isfinite(delta_m) || delta_m <= 0.0)
    throw ConfigError(fmt::format("trajectory metrics: delta_m must be a finite path length > 0 m, got {}",
                                  delta_m));
}

[[nodiscard]] double distance_m(const Pose2& a, const Pose2& b) noexcept {
  return std::hypot(b.x_m - a.x_m, b.y_m - a.y_m);
}

/// T_a^-1 T_b.
[[nodiscard]] Pose2 between(const Pose2& a, const Pose2& b) noexcept { return compose(a.inverse(), b); }

[[nodiscard]] double angle_deg(const Pose2& t) noexcept { return std::abs(wrap_angle_rad(t.yaw_rad)) * kRadToDeg; }

[[nodiscard]] double norm_m(const Pose2& t) noexcept { return std::hypot(t.x_m, t.y_m); }

}  // namespace

ErrorStats error_stats(std::span<const double> errors) {
  ErrorStats s;
  s.count = errors.size();
  if (errors.empty()) {
    s.rmse = s.mean = s.median = s.std = s.min = s.max = kNaN;
    return s;
  }
  const auto n = static_cast<double>(errors.size());
  double sum = 0.0;
  double sum_sq = 0.0;
  for (const double e : errors) {
    sum += e;
    sum_sq += e * e;
  }
  s.mean = sum / n;
  s.rmse = std::sqrt(sum_sq / n);
  double var = 0.0;
  for (const double e : errors) var += (e - s.mean) * (e - s.mean);
  s.std = std::sqrt(var / n);

  std::vector<double> sorted(errors.begin(), errors.end());
  std::sort(sorted.begin(), sorted.end(), [](double a, double b) {
    // NaN sorts last so that min/median stay defined by the finite values and max shows the NaN.
    if (std::isnan(a)) return false;
    if (std::isnan(b)) return true;
    return a < b;
  });
  const std::size_t m = sorted.size() / 2;
  s.median = (sorted.size() % 2 == 1) ? sorted[m] : 0.5 * (sorted[m - 1] + sorted[m]);
  s.min = sorted.front();
  s.max = sorted.back();
  return s;
}

Pose2 align_se2(std::span<const Pose2> estimate, std::span<const Pose2> reference) {
  check_pair(estimate, reference);
  const auto n = static_cast<double>(estimate.size());
  Eigen::Vector2d p_bar = Eigen::Vector2d::Zero();
  Eigen::Vector2d q_bar = Eigen::Vector2d::Zero();
  for (std::size_t k = 0; k < estimate.size(); ++k) {
    p_bar += Eigen::Vector2d(estimate[k].x_m, estimate[k].y_m);
    q_bar += Eigen::Vector2d(reference[k].x_m, reference[k].y_m);
  }
  p_bar /= n;
  q_bar /= n;
  double dot = 0.0;
  double cross = 0.0;
  for (std::size_t k = 0; k < estimate.size(); ++k) {
    const Eigen::Vector2d a = Eigen::Vector2d(estimate[k].x_m, estimate[k].y_m) - p_bar;
    const Eigen::Vector2d b = Eigen::Vector2d(reference[k].x_m, reference[k].y_m) - q_bar;
    dot += a.dot(b);
    cross += a.x() * b.y() - a.y() * b.x();
  }
  const double theta = (dot == 0.0 && cross == 0.0) ? 0.0 : std::atan2(cross, dot);
  const double c = std::cos(theta);
  const double s = std::sin(theta);
  const Eigen::Vector2d t = q_bar - Eigen::Vector2d(c * p_bar.x() - s * p_bar.y(), s * p_bar.x() + c * p_bar.y());
  return {t.x(), t.y(), theta};
}

ApeResult absolute_pose_error(std::span<const Pose2> estimate, std::span<const Pose2> reference,
                              TrajectoryAlignment alignment) {
  check_pair(estimate, reference);
  ApeResult r;
  switch (alignment) {
    case TrajectoryAlignment::kNone:
      r.alignment = Pose2{};
      break;
    case TrajectoryAlignment::kOrigin:
      r.alignment = compose(reference.front(), estimate.front().inverse());
      break;
    case TrajectoryAlignment::kSe2:
      r.alignment = align_se2(estimate, reference);
      break;
    default:
      throw ConfigError(fmt::format("trajectory metrics: unknown alignment {}", static_cast<int>(alignment)));
  }
  r.translation_m.reserve(estimate.size());
  r.rotation_deg.reserve(estimate.size());
  for (std::size_t k = 0; k < estimate.size(); ++k) {
    const Pose2 e = between(reference[k], compose(r.alignment, estimate[k]));
    r.translation_m.push_back(norm_m(e));
    r.rotation_deg.push_back(angle_deg(e));
  }
  r.translation_stats_m = error_stats(r.translation_m);
  r.rotation_stats_deg = error_stats(r.rotation_deg);
  return r;
}

std::vector<std::pair<std::size_t, std::size_t>> rpe_segments_by_path(std::span<const Pose2> reference,
                                                                      double delta_m) {
  if (reference.empty()) throw ConfigError("trajectory metrics: reference must not be empty");
  check_finite(reference, "reference");
  check_delta(delta_m);
  std::vector<std::pair<std::size_t, std::size_t>> segments;
  std::size_t start = 0;
  double path = 0.0;
  for (std::size_t k = 1; k < reference.size(); ++k) {
    path += distance_m(reference[k - 1], reference[k]);
    if (path >= delta_m) {
      segments.emplace_back(start, k);
      start = k;
      path = 0.0;
    }
  }
  return segments;
}

RpeResult relative_pose_error(std::span<const Pose2> estimate, std::span<const Pose2> reference,
                              double delta_m) {
  check_pair(estimate, reference);
  check_delta(delta_m);
  RpeResult r;
  const auto pairs = rpe_segments_by_path(reference, delta_m);
  r.segments.reserve(pairs.size());
  std::vector<double> t_pct;
  std::vector<double> r_deg_m;
  std::vector<double> t_m;
  std::vector<double> r_deg;
  for (const auto& [i, j] : pairs) {
    RpeSegment seg;
    seg.i = i;
    seg.j = j;
    for (std::size_t k = i; k < j; ++k) seg.distance_m += distance_m(reference[k], reference[k + 1]);
    const Pose2 e = between(between(reference[i], reference[j]), between(estimate[i], estimate[j]));
    seg.translation_m = norm_m(e);
    seg.rotation_deg = angle_deg(e);
    seg.translation_pct = 100.0 * seg.translation_m / seg.distance_m;
    seg.rotation_deg_per_m = seg.rotation_deg / seg.distance_m;
    t_pct.push_back(seg.translation_pct);
    r_deg_m.push_back(seg.rotation_deg_per_m);
    t_m.push_back(seg.translation_m);
    r_deg.push_back(seg.rotation_deg);
    r.segments.push_back(seg);
  }
  r.translation_stats_pct = error_stats(t_pct);
  r.rotation_stats_deg_per_m = error_stats(r_deg_m);
  r.translation_stats_m = error_stats(t_m);
  r.rotation_stats_deg = error_stats(r_deg);
  return r;
}

double path_length_m(std::span<const Pose2> poses) {
  check_finite(poses, "poses");
  double length = 0.0;
  for (std::size_t k = 1; k < poses.size(); ++k) length += distance_m(poses[k - 1], poses[k]);
  return length;
}

EndPointError end_point_error(std::span<const Pose2> estimate, std::span<const Pose2> reference) {
  check_pair(estimate, reference);
  EndPointError e;
  const Pose2 d = between(reference.back(), estimate.back());
  e.translation_m = norm_m(d);
  e.rotation_deg = angle_deg(d);
  e.path_length_m = path_length_m(reference);
  e.translation_pct = e.path_length_m > 0.0 ? 100.0 * e.translation_m / e.path_length_m : kNaN;
  return e;
}

}  // namespace mvnav
