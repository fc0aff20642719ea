#include "mvnav/reference_interval.hpp"

#include "filters.hpp"
#include "mvnav/error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

namespace mvnav {
namespace {

/// Share of the search range at which a median is treated as truncated.
constexpr double kNearLimitShare = 0.75;
/// Largest lengthening per update (a still robot grows the interval geometrically).
constexpr double kMaxGrowth = 4.0;
/// Smallest median used as a divisor, px (the growth cap makes its exact value irrelevant).
constexpr double kTinyMotionPx = 1e-9;

}  // namespace

double median_motion_px(const MotionField& field) {
  std::vector<double> len;
  len.reserve(field.size());
  for (const BlockVector& v : field.vectors())
    if (v.direction() == RefDirection::kPast) len.push_back(v.motion_px().norm());
  if (len.empty()) return std::numeric_limits<double>::quiet_NaN();
  return detail::median_in_place(len);
}

double search_limit_share(const MotionField& field, double range_px, double top_fraction) {
  if (!(range_px > 0.0) || field.width_px() <= 0 || field.height_px() <= 0) return 0.0;
  const double top_px = top_fraction * field.height_px();
  int first_row_px = 0;
  while (first_row_px + 8 < top_px) first_row_px += 16;
  const double area = static_cast<double>(field.width_px()) * std::max(0, field.height_px() - first_row_px);
  if (area <= 0.0) return 0.0;
  double covered = 0.0;
  double at_limit = 0.0;
  for (const BlockVector& v : field.vectors()) {
    if (v.direction() != RefDirection::kPast || v.dst_y < top_px) continue;
    const double a = static_cast<double>(v.w) * v.h;
    covered += a;
    const Eigen::Vector2d m = v.motion_px();
    if (std::max(std::abs(m.x()), std::abs(m.y())) >= range_px - 1.0) at_limit += a;
  }
  return std::clamp((at_limit + std::max(0.0, area - covered)) / area, 0.0, 1.0);
}

bool near_search_range(const MotionField& field, double motion_px, double range_px, double top_fraction) {
  if (!(range_px > 0.0) || field.type() != PictureType::kP) return false;
  return (std::isfinite(motion_px) && motion_px > 0.5 * range_px) ||
         search_limit_share(field, range_px, top_fraction) > 0.2;
}

void ReferenceIntervalParams::validate() const {
  if (!(min_motion_px > 0.0) || !std::isfinite(min_motion_px))
    throw ConfigError(fmt::format("reference interval: min_motion_px must be a positive finite number, got {}",
                                  min_motion_px));
  if (!(max_motion_px > min_motion_px) || !std::isfinite(max_motion_px))
    throw ConfigError(fmt::format(
        "reference interval: max_motion_px must be a finite number above min_motion_px ({}), got {}",
        min_motion_px, max_motion_px));
  if (max_interval < 1)
    throw ConfigError(fmt::format("reference interval: max_interval must be at least 1, got {}", max_interval));
  if (!(still_motion_px >= 0.0) || !(still_motion_px < min_motion_px))
    throw ConfigError(fmt::format("reference interval: still_motion_px must be in [0, min_motion_px = {}), got {}",
                                  min_motion_px, still_motion_px));
  if (still_max_interval < 1)
    throw ConfigError(fmt::format("reference interval: still_max_interval must be at least 1, got {}",
                                  still_max_interval));
  if (!(search_range_px >= 0.0) || !std::isfinite(search_range_px) ||
      (search_range_px > 0.0 && kNearLimitShare * search_range_px <= max_motion_px))
    throw ConfigError(fmt::format(
        "reference interval: search_range_px must be 0 (unknown) or above max_motion_px / {} = {}, got {}",
        kNearLimitShare, max_motion_px / kNearLimitShare, search_range_px));
}

ReferenceIntervalController::ReferenceIntervalController(const ReferenceIntervalParams& params)
    : params_(params) {
  params_.validate();
}

int ReferenceIntervalController::update(double median_motion_px) {
  const double m = median_motion_px;
  if (!(m >= 0.0) || !std::isfinite(m)) return interval_;  // NaN, negative, inf: unknown
  const int k = interval_;
  if (params_.search_range_px > 0.0 && m >= kNearLimitShare * params_.search_range_px) {
    interval_ = 1;
    last_rate_ = std::numeric_limits<double>::quiet_NaN();  // the median underestimates the motion
    return interval_;
  }
  const double target = std::sqrt(params_.min_motion_px * params_.max_motion_px);
  const double kd = static_cast<double>(k);
  // Motion per camera frame, and where it is heading: a robot that speeds up moves more in
  // the next interval than in this one. Linear extrapolation of the per-frame rate over one
  // more step (never below the rate itself).
  const double rate = m / kd;
  const double predicted_rate = std::isfinite(last_rate_) && rate > last_rate_ ? 2.0 * rate - last_rate_ : rate;
  last_rate_ = rate;
  const double m_next = predicted_rate * kd;  // the next step at the same interval
  if (m_next > params_.max_motion_px) {
    const double want = std::round(target / predicted_rate);
    interval_ = std::clamp(static_cast<int>(std::max(want, 1.0)), 1, std::max(k - 1, 1));
  } else if (m < params_.min_motion_px) {
    const double want = std::min(kd * target / std::max(m_next, kTinyMotionPx), kMaxGrowth * kd);
    const double capped = std::min(std::round(want), static_cast<double>(params_.max_interval));
    if (m < params_.still_motion_px)  // no visible motion: at most still_max_interval (shrinks a longer one)
      interval_ = std::min({static_cast<int>(kMaxGrowth) * k, params_.still_max_interval, params_.max_interval});
    else
      interval_ = std::clamp(static_cast<int>(capped), std::min(k + 1, params_.max_interval), params_.max_interval);
  }
  return interval_;
}

}  // namespace mvnav
