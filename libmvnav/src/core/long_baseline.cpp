#include "mvnav/long_baseline.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace mvnav {

void LongBaselineParams::validate() const {
  if (!(slow_motion_px > 0.0 && std::isfinite(slow_motion_px)))
    throw ConfigError(fmt::format("LongBaselineParams::slow_motion_px {}: expected > 0", slow_motion_px));
  if (!(target_motion_px > 0.0 && std::isfinite(target_motion_px)))
    throw ConfigError(fmt::format("LongBaselineParams::target_motion_px {}: expected > 0", target_motion_px));
  if (max_frames < 2 || max_frames > 15)
    throw ConfigError(fmt::format("LongBaselineParams::max_frames {}: expected 2..15", max_frames));
  if (!(max_disagreement_m > 0.0 && std::isfinite(max_disagreement_m)))
    throw ConfigError(fmt::format("LongBaselineParams::max_disagreement_m {}: expected > 0", max_disagreement_m));
  if (!(anchor_consensus_share >= 0.0 && anchor_consensus_share <= 1.0))
    throw ConfigError(fmt::format("LongBaselineParams::anchor_consensus_share {}: expected 0..1", anchor_consensus_share));
  if (!(anchor_tolerance_share >= 0.0 && std::isfinite(anchor_tolerance_share)))
    throw ConfigError(fmt::format("LongBaselineParams::anchor_tolerance_share {}: expected >= 0", anchor_tolerance_share));
  if (!(key_motion_px >= 0.0 && std::isfinite(key_motion_px)))
    throw ConfigError(fmt::format("LongBaselineParams::key_motion_px {}: expected >= 0", key_motion_px));
  if (!(intra_anchor_motion_px >= 0.0 && std::isfinite(intra_anchor_motion_px)))
    throw ConfigError(fmt::format("LongBaselineParams::intra_anchor_motion_px {}: expected >= 0", intra_anchor_motion_px));
  if (max_key_frames < 2 || max_key_frames > max_frames)
    throw ConfigError(fmt::format("LongBaselineParams::max_key_frames {}: expected 2..max_frames", max_key_frames));
  if (min_inliers < 1) throw ConfigError(fmt::format("LongBaselineParams::min_inliers {}: expected >= 1", min_inliers));
  if (max_key_age_frames != 0 && (max_key_age_frames < max_frames || max_key_age_frames > 1000))
    throw ConfigError(fmt::format("LongBaselineParams::max_key_age_frames {}: expected 0 or max_frames..1000",
                                  max_key_age_frames));
  if (!(key_refresh_motion_px >= target_motion_px && std::isfinite(key_refresh_motion_px)))
    throw ConfigError(fmt::format("LongBaselineParams::key_refresh_motion_px {}: expected >= target_motion_px",
                                  key_refresh_motion_px));
}

const Pose2* LongBaseline::pose_back(int d) const noexcept {
  if (d >= 1 && d <= history()) return &poses_[static_cast<std::size_t>(d - 1)];
  if (d >= 1 && d == key_frames_back()) return &key_pose_;
  return nullptr;
}

bool LongBaseline::key_due(double step_motion_px) const noexcept {
  if (params_.max_key_age_frames == 0 || !(step_motion_px < params_.slow_motion_px)) return false;
  return key_age_ < 0 || key_motion_px_ >= params_.key_refresh_motion_px || key_age_ + 1 >= params_.max_key_age_frames;
}

void LongBaseline::hold_key() {
  if (poses_.empty()) return;
  key_pose_ = poses_.front();
  key_age_ = 0;
  key_motion_px_ = 0.0;
}

LongBaseline::LongBaseline(const LongBaselineParams& params) : params_(params) { params_.validate(); }

int LongBaseline::baseline(const PlanarStep& one_frame) const noexcept {
  if (one_frame.status != PlanarStatus::kOk || !std::isfinite(one_frame.model_motion_px) ||
      one_frame.model_motion_px >= params_.slow_motion_px)
    return 0;
  double sum = one_frame.model_motion_px;
  int d = 1;
  while (d < history() && d < params_.max_frames && sum < params_.target_motion_px) {
    const double m = motions_[static_cast<std::size_t>(d - 1)];
    if (!std::isfinite(m)) break;  // a step of unknown size: the baseline ends before it
    sum += m;
    ++d;
  }
  // Not far enough, for want of history: the held key, when it lies further back.
  if (sum < params_.target_motion_px && d == std::min(history(), params_.max_frames) && key_frames_back() > d &&
      key_motion_px_ < params_.key_refresh_motion_px)  // not a key left far behind by a fast spell
    return key_frames_back();
  return d >= 2 ? d : 0;
}

Pose2 LongBaseline::predicted(int d, const PlanarStep& one_frame) const {
  const Pose2* kp = pose_back(d);
  if (kp == nullptr) throw ConfigError(fmt::format("LongBaseline::predicted: {} frames back, history {}", d, history()));
  const Pose2& key = *kp;
  const Pose2 prev_pose = poses_.front();
  return compose(key.inverse(), compose(prev_pose, Pose2{one_frame.forward_m, one_frame.lateral_m, one_frame.yaw_rad}));
}

bool LongBaseline::step(int d, const PlanarStep& measured, const PlanarStep& one_frame, PlanarStep& out) const {
  const Pose2* kp = pose_back(d);
  if (d < 2 || kp == nullptr || measured.status != PlanarStatus::kOk || measured.inliers < params_.min_inliers)
    return false;
  const Pose2 pose = compose(*kp, Pose2{measured.forward_m, measured.lateral_m, measured.yaw_rad});
  const Pose2 s = compose(poses_.front().inverse(), pose);
  // A match a period away on a repeating floor (bricks, tiles) passes every other check.
  if (std::abs(s.x_m - one_frame.forward_m) > params_.max_disagreement_m ||
      std::abs(s.y_m - one_frame.lateral_m) > params_.max_disagreement_m ||
      std::abs(wrap_angle_rad(s.yaw_rad - one_frame.yaw_rad)) > 0.2 * std::numbers::pi / 180.0)
    return false;
  out = measured;
  out.forward_m = s.x_m, out.lateral_m = s.y_m, out.yaw_rad = s.yaw_rad;
  // The long field's image motion and covariance are d frames'; one frame's share of both.
  out.model_motion_px = measured.model_motion_px / d;
  out.covariance = measured.covariance / d;
  return true;
}

bool LongBaseline::anchor_step(int d, const PlanarStep& measured, const PlanarStep& seed, std::size_t field_blocks,
                               PlanarStep& out) const {
  const Pose2* kp = pose_back(d);
  if (d < 2 || kp == nullptr || measured.status != PlanarStatus::kOk || measured.inliers < params_.min_inliers)
    return false;
  const Pose2& key = *kp;
  const Pose2 predicted = this->predicted(d, seed);
  const double share = params_.anchor_tolerance_share;
  // Most of a well measured field agreeing on one motion stands on its own: the B-frames'
  // carried steps are the poorer guess then.
  const bool consensus = measured.inliers >= params_.min_inliers &&
                         static_cast<double>(measured.inliers) >= params_.anchor_consensus_share * static_cast<double>(field_blocks);
  const bool agrees = std::hypot(measured.forward_m - predicted.x_m, measured.lateral_m - predicted.y_m) <=
                          params_.max_disagreement_m + share * std::hypot(predicted.x_m, predicted.y_m) &&
                      std::abs(wrap_angle_rad(measured.yaw_rad - predicted.yaw_rad)) <=
                          0.2 * std::numbers::pi / 180.0 + share * std::abs(predicted.yaw_rad);
  if (!consensus && !agrees) return false;
  const Pose2 s = compose(poses_.front().inverse(), compose(key, Pose2{measured.forward_m, measured.lateral_m, measured.yaw_rad}));
  out = measured;
  out.forward_m = s.x_m, out.lateral_m = s.y_m, out.yaw_rad = s.yaw_rad;
  out.model_motion_px = measured.model_motion_px / d;
  out.covariance = measured.covariance / d;
  return true;
}

void LongBaseline::record(const Pose2& pose, double step_motion_px) {
  if (key_age_ >= 0) {
    ++key_age_;
    key_motion_px_ += step_motion_px;  // a step of unknown size (NaN) ends the key's use
    if (!std::isfinite(key_motion_px_) || (params_.max_key_age_frames > 0 && key_age_ >= params_.max_key_age_frames))
      key_age_ = -1;
  }
  poses_.push_front(pose);
  motions_.push_front(step_motion_px);
  if (static_cast<int>(poses_.size()) > params_.max_frames) poses_.pop_back(), motions_.pop_back();
}

}  // namespace mvnav
