#pragma once
/// @file reference_interval.hpp  "Adaptive frame rate" (thesis Chapter VIII) done by choosing
/// the reference interval: how many camera frames apart the encoder's reference and current
/// pictures are. A slow robot (or a high frame rate) moves a fraction of a pixel per frame,
/// where quarter-pel rounding dominates; encoding only every k-th camera frame makes each
/// measured step k times longer, so the same rounding error is k times smaller relative to
/// it. A fast robot shortens the interval again, down to every frame.
///
/// Pure policy, no I/O: the caller measures each encoded step's size on the image, px (the
/// planar fit's PlanarStep::model_motion_px, or the median |motion| of the vectors) and
/// feeds it to update(); interval() tells how many camera frames to skip
/// before the next frame given to the encoder (1 = every frame).
///
/// Policy (k = interval(), m = the median |motion| of the step just measured over k frames,
/// target = sqrt(min_motion_px * max_motion_px), the geometric middle of the band):
///  - m NaN or negative: unknown, k is kept;
///  - search_range_px > 0 and m >= 0.75 * search_range_px: the vectors are near the encoder's
///    search range, so the real motion may be far larger than measured: k = 1 at once;
///  - m < min_motion_px: k' = round(k * target / max(m, 1e-9)), at least k + 1, at most 4 k,
///    at most max_interval; no division by zero. But a step without visible motion
///    (m < still_motion_px: every vector rounded to zero) lengthens k only up to
///    still_max_interval: a robot at rest gains nothing from a long interval, and the first
///    step after it drives off must stay small enough to match (docs/decisions.md), while a
///    very slow robot still shows motion from k = 4 on and then grows on;
///  - the decisions use the motion the next step is heading for: r = m / k px per camera
///    frame, extrapolated one step when it grew (r' = 2 r - r_last, else r' = r; measured in
///    the odometry bench: a robot accelerating at 300 mm/s^2 from rest at interval 4 moved
///    2.4 cm, then 7.2 cm in the next 4 frames, beyond what the brick floor matches);
///  - r' k > max_motion_px: k' = round(target / r'), at least 1, at most k - 1 (when k > 1);
///  - otherwise k is kept.
/// For a robot moving s px per camera frame (m = s k) the step lands inside the band within a
/// few updates (x4 per step while lengthening: 1 -> 4 -> 16 -> 60 with the defaults) and then
/// stays (the band is the hysteresis). An uncapped jump lands at k = round(target / s), within
/// s / 2 of target; a x4-capped one may land anywhere in the band. The band must be wide
/// enough for an integer k to exist: max / min >= 2 suffices for s below min_motion_px.
/// Limit: a robot slower than still_motion_px / still_max_interval (1/32 px per camera frame,
/// 2-5 mm/s at 30 fps with the thesis camera) looks still and stays at still_max_interval.
#include "mvnav/export.hpp"
#include "mvnav/motion_field.hpp"

#include <limits>

namespace mvnav {

/// Median |motion| of a field's past-reference vectors, px (zero vectors included: a still
/// robot's skipped blocks); NaN when the field has none. What update() is fed when no
/// estimator's own median (PlanarStep::median_motion_px) is at hand.
[[nodiscard]] MVNAV_API double median_motion_px(const MotionField& field);

/// Share of a field's evaluated area (whole 16-px macroblock rows whose centre is at or below
/// top_fraction * height, by picture area) whose blocks are near the encoder's search range
/// `range_px`: past-reference vectors with max(|mx|, |my|) >= range_px - 1 (the rule of
/// PlanarParams::search_range_px) plus the area without any vector (intra-coded blocks).
/// FFmpeg's encoders code a block whose motion is beyond me_range as intra rather than
/// truncate it (ff_fix_long_mvs), so the at-limit vectors alone stay at 10-20 % even when the
/// range is far too small. In [0, 1]; 0 when range_px <= 0 or the field has no size.
[[nodiscard]] MVNAV_API double search_limit_share(const MotionField& field, double range_px, double top_fraction);

/// Whether a P field's step is near the encoder's search range `range_px` (> 0): its motion
/// (`motion_px`, e.g. median_motion_px() or the planar fit's; NaN = unknown) above half the
/// range, or more than 20 % of the evaluated area near it (search_limit_share()). Then the
/// vectors may under-read the motion, and an encoder that may re-open doubles its range
/// (IntervalEncoder, LiveSource). False for other picture types or range_px <= 0.
[[nodiscard]] MVNAV_API bool near_search_range(const MotionField& field, double motion_px, double range_px,
                                     double top_fraction);

/// Parameters of ReferenceIntervalController. Use designated initialisers.
struct MVNAV_API ReferenceIntervalParams {
  /// Steps whose median |motion| is below this lengthen the interval, px (> 0).
  double min_motion_px = 6.0;
  /// Steps whose median |motion| is above this shorten the interval, px (> min_motion_px).
  double max_motion_px = 12.0;
  /// Longest interval, camera frames (>= 1; 1 = the controller never skips frames).
  int max_interval = 60;
  /// Steps whose median |motion| is below this show no motion at all, px (>= 0, < min_motion_px).
  double still_motion_px = 0.125;
  /// Longest interval a step without visible motion can lead to, camera frames (>= 1; never
  /// more than max_interval).
  int still_max_interval = 4;
  /// The encoder's search range, px; 0 = unknown (>= 0; when > 0 it must exceed
  /// max_motion_px / 0.75). A median at or above 0.75 x this drops the interval to 1 at once:
  /// the vectors may be truncated, so the median underestimates the motion and a
  /// proportional shortening would take many steps.
  double search_range_px = 0.0;
  /// Throws ConfigError naming the field when a value is out of range.
  void validate() const;
  friend bool operator==(const ReferenceIntervalParams&, const ReferenceIntervalParams&) = default;
};

/// Chooses the next reference interval from the last measured step. Not thread-safe.
class MVNAV_API ReferenceIntervalController {
 public:
  /// Throws ConfigError for invalid params. Starts at interval 1.
  explicit ReferenceIntervalController(const ReferenceIntervalParams& params = {});
  [[nodiscard]] const ReferenceIntervalParams& params() const noexcept { return params_; }
  /// Camera frames between the encoder's reference and its next picture, >= 1.
  [[nodiscard]] int interval() const noexcept { return interval_; }
  /// Feeds the step just measured over interval() frames: its median |motion| in px (NaN or
  /// negative = unknown, e.g. no vectors: the interval is kept). Returns the new interval.
  int update(double median_motion_px);
  /// Back to interval 1 (e.g. after an I-frame or a lost frame).
  void reset() noexcept {
    interval_ = 1;
    last_rate_ = std::numeric_limits<double>::quiet_NaN();
  }

 private:
  ReferenceIntervalParams params_;
  int interval_ = 1;
  double last_rate_ = std::numeric_limits<double>::quiet_NaN();  ///< last step's px per camera frame
};

}  // namespace mvnav
