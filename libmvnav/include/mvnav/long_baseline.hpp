#pragma once
/// @file long_baseline.hpp  Slow motion measured over several frames, one step per frame.
///
/// A frame's motion of a few pixels or less is at the scale of the codec's rounding, of
/// blocks the codec copied, and of the matcher's noise; a slow robot's fraction of a pixel
/// is lost in them. LongBaseline measures such a frame against the picture d frames back
/// instead (about target_motion_px of motion), and turns that into the frame's own step through
/// the poses already known: pose(i) = pose(i - d) * T(i - d -> i), step = pose(i - 1)^-1 pose(i).
/// Errors then add once per baseline, not once per frame, and the steps still sum to the path.
#include "mvnav/export.hpp"
#include "mvnav/planar.hpp"
#include "mvnav/pose2.hpp"

#include <deque>

namespace mvnav {

struct MVNAV_API LongBaselineParams {
  /// A one-frame step whose image motion (PlanarStep::model_motion_px) is below this is
  /// measured over a longer baseline, px (> 0).
  double slow_motion_px = 8.0;
  /// The baseline is the shortest with at least this much image motion (the steps' sum), px (> 0).
  double target_motion_px = 8.0;
  /// A long measurement whose step differs from the one-frame fit by more than this (either
  /// translation component, m) or 0.2 deg is a wrong match and not used.
  double max_disagreement_m = 0.002;
  /// An I/P frame's measurement against the last I/P picture may differ from what the
  /// B-frames between carried by this share of the predicted motion (plus the limits above).
  double anchor_tolerance_share = 0.5;
  /// See LongBaseline::anchor_step(), 0..1.
  double anchor_consensus_share = 0.6;
  /// Fast motion (slow_motion_px or more a frame) without B-frames: every
  /// ceil(key_motion_px / motion) frames (2..max_key_frames) a frame is measured against the
  /// picture that many frames back, as an anchor; 0 = never.
  double key_motion_px = 40.0;
  int max_key_frames = 3;
  /// With B-frames, an anchor is measured against the last I picture instead of the last I/P
  /// one when the image moved at most this much since (px; 0 = never); where that is refused,
  /// against the I/P picture as before.
  double intra_anchor_motion_px = 40.0;
  /// Longest baseline, frames (2..15; the pictures a MotionNormaliser keeps bound it).
  int max_frames = 12;
  /// A long measurement with fewer inliers is not used (the one-frame step is), (>= 1).
  int min_inliers = 20;
  /// Slower still (the max_frames kept do not reach target_motion_px): one key picture is held
  /// beyond them, for up to this many frames (0 = none; max_frames..1000), and a new one taken
  /// once the image has moved key_refresh_motion_px since it (>= target_motion_px).
  int max_key_age_frames = 300;
  double key_refresh_motion_px = 16.0;
  /// Throws ConfigError naming the field when a value is out of range.
  void validate() const;
};

/// The pose history and the rules; pure, no pictures. Feed every applied step (record()).
class MVNAV_API LongBaseline {
 public:
  explicit LongBaseline(const LongBaselineParams& params = {});
  [[nodiscard]] const LongBaselineParams& params() const noexcept { return params_; }
  /// Frames back to measure the current frame against given its one-frame fit: the shortest
  /// baseline whose steps (this one and the recorded ones) move the image target_motion_px,
  /// else the held key when it is older, else the longest kept; 0 = none (not slow, no
  /// estimate, or under 2 frames of history).
  [[nodiscard]] int baseline(const PlanarStep& one_frame) const noexcept;
  /// The pose of the current frame seen from the frame `d` back, predicted with the one-frame
  /// step (the seed of the long measurement). Precondition: 1 <= d <= history, or d = key_frames_back().
  [[nodiscard]] Pose2 predicted(int d, const PlanarStep& one_frame) const;
  /// The current frame's step (`out`) from `measured` = T(i - d -> i), the fit of the long
  /// field; false when it is not to be trusted (no estimate, few inliers, or it disagrees
  /// with the one-frame fit).
  [[nodiscard]] bool step(int d, const PlanarStep& measured, const PlanarStep& one_frame, PlanarStep& out) const;
  /// The same for an I/P frame measured against the last I/P picture `d` frames back, over
  /// B-frames that carried `seed` on: the check against the seed is proportional (the
  /// carried steps may be off by a share of the motion), a match a floor period away still
  /// fails it.
  /// A fit whose inliers are at least anchor_consensus_share of the field's `field_blocks`
  /// (and min_inliers) is taken without that check.
  [[nodiscard]] bool anchor_step(int d, const PlanarStep& measured, const PlanarStep& seed, std::size_t field_blocks,
                                 PlanarStep& out) const;
  /// The pose after the current frame's step was applied, and that step's image motion
  /// (PlanarStep::model_motion_px; NaN: unknown). Call once per frame, in order.
  void record(const Pose2& pose, double step_motion_px);
  /// After record(): whether the frame just recorded should become the held key (a slow
  /// step, and no key, or one the image moved key_refresh_motion_px from, or too old).
  [[nodiscard]] bool key_due(double step_motion_px) const noexcept;
  /// The frame just recorded becomes the held key (its picture is the caller's to keep).
  void hold_key();
  /// Forgets the held key (its picture is gone, or frames were skipped).
  void drop_key() noexcept { key_age_ = -1; }
  /// Frames back to the held key (1 = the frame just recorded); 0 = none.
  [[nodiscard]] int key_frames_back() const noexcept { return key_age_ >= 0 ? key_age_ + 1 : 0; }
  /// Forgets the history (a gap, a new stream).
  void reset() noexcept { poses_.clear(), motions_.clear(), key_age_ = -1; }
  [[nodiscard]] int history() const noexcept { return static_cast<int>(poses_.size()); }

 private:
  /// The pose `d` frames back (the kept history or the held key); nullptr when unknown.
  [[nodiscard]] const Pose2* pose_back(int d) const noexcept;

  LongBaselineParams params_;
  Pose2 key_pose_{};
  int key_age_ = -1;         // frames since the held key was recorded; -1 = none
  double key_motion_px_ = 0; // image motion since it
  std::deque<Pose2> poses_;     // poses_[k]: the pose of the frame k + 1 back
  std::deque<double> motions_;  // motions_[k]: the image motion of that frame's step, px
};

}  // namespace mvnav
