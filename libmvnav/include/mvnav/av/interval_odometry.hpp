#pragma once
/// @file interval_odometry.hpp  The re-encoded path of an odometry run (mvnav-odom
/// --reference-interval, --me-range-px): the decoded camera pictures are encoded again by an
/// IntervalEncoder (interval_encoder.hpp), each encoded step is measured by the run's method
/// and recorded in its OdometryRun (mvnav/odometry_run.hpp), and the planar fit of each step
/// feeds the encoder's interval back. One camera frame of look-ahead: the last one is always
/// encoded, so no motion at the end is lost to a long interval. Not thread-safe.
#include "mvnav/av/interval_encoder.hpp"
#include "mvnav/export.hpp"
#include "mvnav/image.hpp"
#include "mvnav/motion_field.hpp"
#include "mvnav/odometry_run.hpp"
#include "mvnav/pipeline.hpp"
#include "mvnav/planar.hpp"
#include "mvnav/vodometry.hpp"

#include <cstdint>
#include <functional>
#include <optional>
#include <string>

namespace mvnav::av {

class MVNAV_API IntervalOdometry {
 public:
  /// Called for every recorded step with the camera picture it ends on.
  using StepSink = std::function<void(const OdometryRunFrame& frame, const GrayImage& picture)>;

  /// `run` (kept by reference) gives the method, its parameters and the camera, and records
  /// the steps; the encoder's frame size is `options`' (pictures are cropped to it).
  /// Throws as IntervalEncoder.
  IntervalOdometry(OdometryRun& run, const IntervalEncoderOptions& options);

  /// The next camera frame, taken at `time_s`; the one before it is analysed now (its steps,
  /// if any, go to `sink`).
  void push(double time_s, const GrayImage& picture, const StepSink& sink);
  /// No more frames: analyses the held one as the last.
  void finish(const StepSink& sink);

  [[nodiscard]] const IntervalEncoder& encoder() const noexcept { return encoder_; }
  /// ", re-encoded with mpeg4 (...), mean reference interval ..." for a run's summary line.
  [[nodiscard]] std::string summary(std::int64_t camera_frames) const;

 private:
  /// Camera frame `index` (the held one); `last` when no frame follows.
  void analyse(std::int64_t index, bool last, const StepSink& sink);
  /// The camera (and the method's estimators) for this encoded field.
  void start(const MotionField& field);
  /// The planar fit of a step before it is used (a failed long step is re-measured frame by
  /// frame instead).
  const PlanarStep& probe(const MotionField& field);
  /// Records the step of one encoded field; returns its planar fit for the interval feedback
  /// (NaN model motion: unknown).
  PlanarStep record(const MotionField& field, const GrayImage& picture, const StepSink& sink);

  OdometryRun& run_;
  IntervalEncoderOptions options_;
  IntervalEncoder encoder_;
  PlanarParams planar_params_;
  std::optional<PlanarOdometry> planar_;
  std::optional<VOdometry> thesis_;
  std::optional<PlanarEstimator> step_meter_;  // thesis method: the planar fit sizing the step
  std::optional<PlanarStep> pending_step_;     // measured by probe(), not yet applied
  std::optional<PlanarStep> pending_meter_;
  StepDebug debug_;
  PipelineFrame frame_;
  MotionField encoded_;
  GrayImage held_;
  double held_time_s_ = 0.0;
  bool holding_ = false;
  std::int64_t next_index_ = 0;
};

}  // namespace mvnav::av
