#pragma once
/// @file interval_encoder.hpp  The "adaptive frame rate" on pictures: an mpeg4 MvEncoder that
/// is given only every k-th camera frame (k fixed, or chosen by ReferenceIntervalController
/// from the measured step sizes), that raises its search range when steps at interval 1
/// approach it, and that re-measures a long step which failed frame by frame.
///
/// Use, per camera frame in order (index 0, 1, 2, ...):
///   if (!enc.due(index, last)) { enc.hold(index, time_s, picture); continue; }
///   enc.encode(index, time_s, picture, field);
///   PlanarStep st = <the planar estimate of field>;
///   if (enc.should_remeasure(st, field)) {
///     for (const auto& s : enc.remeasure()) { st = <estimate s.field>; <use it>; }
///     enc.feedback(st, <the last s.field>);   // the controller restarts from the re-measured steps
///   } else { <use the step>; enc.feedback(st, field); }
///
/// Why the re-measurement: the first long step of a turn that starts at once from rest meets
/// an encoder whose predictors are all zero; it codes most blocks intra (no estimate) or
/// matches the wrong texture period (an estimate that fits no rigid motion). The same span
/// re-encoded frame by frame matches. Encoding the held frames again costs only on those
/// rare steps; holding costs a copy of each skipped picture. Measurements: docs/decisions.md.
#include "mvnav/av/mv_encoder.hpp"
#include "mvnav/export.hpp"
#include "mvnav/image.hpp"
#include "mvnav/motion_field.hpp"
#include "mvnav/planar.hpp"
#include "mvnav/reference_interval.hpp"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace mvnav::av {

/// Options of IntervalEncoder. Use designated initialisers.
struct IntervalEncoderOptions {
  bool automatic = false;       ///< ReferenceIntervalController chooses k
  int fixed_interval = 1;       ///< k when not automatic (>= 1)
  ReferenceIntervalParams controller{};
  int me_range_px = 0;          ///< 0 = codec default (no range raising)
  int max_me_range_px = 64;     ///< the range is doubled up to this
  double eval_top_fraction = 0.4;  ///< the estimator's evaluated area, for search_limit_share()
  /// Automatic only: keep the skipped pictures and re-measure a long step without an
  /// estimate frame by frame (see the file comment).
  bool remeasure_failed_steps = true;
  /// A step whose planar fit has a robust residual sigma (PlanarStep::sigma_px) above this,
  /// px, has failed like one without an estimate (> 0); between good and wrong matches
  /// (docs/decisions.md).
  double max_sigma_px = 3.0;
  int width_px = 320;
  int height_px = 240;
  double frame_rate_hz = 30.0;
  std::string codec_options;    ///< EncoderOptions::codec_options
  /// EncoderOptions::motion_search: SATD, the better odometry search (mv_encoder.cpp).
  MotionSearch motion_search = MotionSearch::kSatd;
  /// EncoderOptions::texture_centroids: fields carry their blocks' texture centroids.
  bool texture_centroids = true;
};

/// Chooses which camera frames to encode and encodes them. Not thread-safe.
class MVNAV_API IntervalEncoder {
 public:
  /// One re-measured step: the field of camera frame `index` against the frame before it.
  struct Step {
    MotionField field;
    GrayImage picture;  ///< camera frame `index`
  };

  /// Throws ConfigError for an interval < 1 or invalid controller params (and as MvEncoder).
  explicit IntervalEncoder(const IntervalEncoderOptions& options);
  /// Whether camera frame `index` (0-based, consecutive) is due: the first frame, `last`
  /// (the final camera frame, so that no motion at the end is lost), or interval() frames
  /// after the previous encoded one.
  [[nodiscard]] bool due(std::int64_t index, bool last) const;
  /// A camera frame that is not due: kept for a re-measurement when that is enabled (the
  /// pictures of at most one step are kept, so at most the controller's max_interval - 1).
  void hold(std::int64_t index, double time_s, const GrayImage& picture);
  /// Encodes camera frame `index` taken at `time_s`; `out` gets its field with the camera
  /// frame's index and time.
  void encode(std::int64_t index, double time_s, const GrayImage& picture, MotionField& out);
  /// Whether `step` (the planar estimate of `field`) failed: no estimate (too few vectors,
  /// all intra, degenerate: model_motion_px NaN) or a fit worse than max_sigma_px.
  [[nodiscard]] bool failed(const PlanarStep& step) const noexcept;
  /// Whether the step just encoded should be re-measured: automatic with re-measurement on,
  /// a P field spanning more than one camera frame whose frames were held, and `step` (its
  /// planar estimate) failed().
  [[nodiscard]] bool should_remeasure(const PlanarStep& step, const MotionField& field) const;
  /// Re-encodes the span of the step just encoded frame by frame with a fresh encoder primed
  /// with the step's reference picture, which then replaces the current encoder. The steps
  /// (in order, the last one ends at the encoded frame) replace the failed step; the
  /// interval restarts at 1. Valid until the next call of a non-const member.
  const std::vector<Step>& remeasure();
  /// The step just encoded (or the last re-measured one) has the planar estimate `step` and
  /// the field `field`. Automatic: updates the interval from step.model_motion_px; a P step
  /// that failed() at interval > 1 drops it to 1 (the motion may be too large to match); at
  /// interval 1 with the motion above half the search range or more than 20 % of the area
  /// near it, re-opens the encoder with double the range (up to max_me_range_px) before the
  /// next frame.
  void feedback(const PlanarStep& step, const MotionField& field);

  [[nodiscard]] int interval() const noexcept;
  /// Mean camera frames per encoded step (1 before the second encoded frame).
  [[nodiscard]] double mean_interval() const noexcept;
  /// Camera frames given to the encoder (re-measured ones included).
  [[nodiscard]] std::int64_t frames_encoded() const noexcept { return encoded_; }
  /// Steps re-measured frame by frame.
  [[nodiscard]] std::int64_t remeasured_steps() const noexcept { return remeasured_; }
  /// The encoder's current search range, px (0 = codec default).
  [[nodiscard]] int me_range_px() const noexcept { return me_range_px_; }
  /// How often the encoder was re-opened with a doubled range.
  [[nodiscard]] int range_raises() const noexcept { return range_raises_; }

 private:
  struct Held {
    std::int64_t index = 0;
    double time_s = 0.0;
    GrayImage picture;
  };
  [[nodiscard]] MvEncoder open_encoder() const;
  [[nodiscard]] bool holding() const noexcept;
  IntervalEncoderOptions options_;
  std::optional<ReferenceIntervalController> controller_;
  std::optional<MvEncoder> encoder_;
  GrayImage reference_;       ///< the last encoded picture (primes a re-opened encoder)
  GrayImage step_reference_;  ///< the picture before it: the reference of the step just encoded
  std::int64_t step_index_ = -1;  ///< camera frame of the step just encoded
  double step_time_s_ = 0.0;
  std::vector<Held> held_;    ///< skipped pictures of the current (or just encoded) step
  bool step_closed_ = false;  ///< held_ belongs to the step just encoded
  std::vector<Step> steps_;
  MotionField scratch_;
  int me_range_px_ = 0;
  int range_raises_ = 0;
  bool reopen_pending_ = false;
  std::int64_t encoded_ = 0;
  std::int64_t steps_encoded_ = 0;  ///< encode() calls
  std::int64_t remeasured_ = 0;
  std::int64_t first_index_ = 0;
  std::int64_t last_index_ = -1;
};

}  // namespace mvnav::av
