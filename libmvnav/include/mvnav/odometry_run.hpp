#pragma once
/// @file odometry_run.hpp  One odometry run of a recorded stream, as mvnav-odom reports it:
/// per frame a row (the columns of its CSV), the search-range check, and the totals of the
/// summary. Wraps OdometryPipeline (pipeline.hpp) for decoded frames; the re-encoded path
/// (mvnav/av/interval_odometry.hpp) records its steps through the same object, so both give
/// the same rows. Pure: the caller reads the input and writes the rows
/// (mvnav/io/trajectory_writer.hpp). One object per stream; not thread-safe.
#include "mvnav/camera.hpp"
#include "mvnav/export.hpp"
#include "mvnav/geometry.hpp"
#include "mvnav/image.hpp"
#include "mvnav/motion_field.hpp"
#include "mvnav/pipeline.hpp"
#include "mvnav/planar.hpp"
#include "mvnav/pose2.hpp"
#include "mvnav/rectify.hpp"
#include "mvnav/search_limit.hpp"
#include "mvnav/vodometry.hpp"

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace mvnav {

/// One frame of a run: mvnav-odom's CSV columns frame, time_s, type, motion, valid_blocks,
/// step_cm, step_deg, distance_cm, angle_deg, x_cm, y_cm, yaw_deg, here in SI units (the
/// writers convert at the edge).
struct OdometryRow {
  std::int64_t frame = 0;
  double time_s = 0.0;
  PictureType type = PictureType::kUnknown;
  MotionClass motion = MotionClass::kStop;  ///< planar method: the fit's dominant motion
  int valid_blocks = 0;                      ///< planar method: the fit's inliers
  double step_m = 0.0;                       ///< signed forward step
  double step_rad = 0.0;                     ///< signed turn, counter-clockwise positive
  double distance_m = 0.0;                   ///< accumulated signed travel
  double angle_rad = 0.0;                    ///< accumulated turn, not wrapped
  Pose2 pose{};                              ///< rotation centre in the start frame
};

/// The row of a pipeline frame: its planar fit (PipelineFrame::planar) for the planar method,
/// its step for the thesis method; frame, time and type are the frame's.
[[nodiscard]] MVNAV_API OdometryRow odometry_row(const PipelineFrame& frame, OdometryMethod method) noexcept;

/// What an OdometryRun does besides the pipeline.
struct OdometryRunParams {
  OdometryPipelineParams pipeline{};
  /// Search range of the analysed vectors, px, for the at-limit check (0 = unknown: none).
  double search_range_px = 0.0;
  /// Planar method: keep what the fit made of each vector (OdometryRunFrame::planar_uses),
  /// e.g. for pictures; an estimate more per frame.
  bool planar_uses = false;
};

/// One recorded frame; pointers valid until the next push() or record().
struct OdometryRunFrame {
  const PipelineFrame* frame = nullptr;
  OdometryRow row{};
  /// The thesis step's status; kOk for the planar method (its fit's is frame->planar.status).
  StepStatus status = StepStatus::kOk;
  const MotionField* field = nullptr;  ///< the field analysed (one frame of motion per vector)
  const MotionField* raw = nullptr;    ///< the field as decoded (or encoded)
  /// The thesis classifier's records when the pipeline keeps them (thesis_debug), else nullptr.
  const Classification* classification = nullptr;
  /// Planar method: the fit's per-vector use (empty without OdometryRunParams::planar_uses or
  /// for a rectified camera, whose analysed vectors are not the picture's); else nullptr.
  const std::vector<PlanarVectorUse>* planar_uses = nullptr;
};

/// Gives the camera of a stream from its frame size (e.g. a lens calibrated for that size).
using CameraForSize = std::function<CameraSetup(int width_px, int height_px)>;

class MVNAV_API OdometryRun {
 public:
  /// `camera` makes the camera from the first frame's size; `source` names the input in
  /// messages. Throws ConfigError for invalid params.
  OdometryRun(CameraForSize camera, const OdometryRunParams& params, std::string source);

  /// The next decoded frame and, when at hand, its luma (OdometryPipeline::push).
  /// Throws FormatError naming the source when the frame size changes.
  const OdometryRunFrame& push(const MotionField& raw, const GrayImage* picture);
  /// A step measured elsewhere (the re-encoded path): `frame` with its field analysed
  /// `field`, as decoded `raw`. Call camera_for(field) first.
  const OdometryRunFrame& record(const PipelineFrame& frame, const MotionField& field, const MotionField& raw);

  /// The camera, made from this field's size on the first call and checked on later ones.
  /// Throws FormatError naming the source when the size differs from the first frame's.
  const CameraSetup& camera_for(const MotionField& field);
  /// True once a frame was seen (camera_for() called).
  [[nodiscard]] bool started() const noexcept { return setup_.has_value(); }
  /// Valid once started(): the camera as mounted, its rectifier and the ideal camera's table.
  [[nodiscard]] const CameraSetup& setup() const { return *setup_; }
  [[nodiscard]] FieldRectifier& rectifier() { return *rectifier_; }
  [[nodiscard]] const LookupTable& ideal_lut() const { return *ideal_lut_; }

  [[nodiscard]] const OdometryRunParams& params() const noexcept { return params_; }
  [[nodiscard]] bool planar() const noexcept { return params_.pipeline.method == OdometryMethod::kPlanar; }
  /// The evaluated area of the method in use (its eval_top_fraction).
  [[nodiscard]] double eval_top_fraction() const noexcept;
  /// The pipeline of push(); nullptr before the first push() (and on the re-encoded path).
  [[nodiscard]] const OdometryPipeline* pipeline() const noexcept { return pipeline_ ? &*pipeline_ : nullptr; }
  [[nodiscard]] const SearchLimitMonitor& search_limit() const noexcept { return limit_; }

  [[nodiscard]] std::int64_t frames() const noexcept { return frames_; }
  [[nodiscard]] const Pose2& pose() const noexcept { return pose_; }
  [[nodiscard]] double distance_m() const noexcept { return distance_m_; }
  [[nodiscard]] double turn_rad() const noexcept { return turn_rad_; }

 private:
  void check_search_limit(const PipelineFrame& frame, const MotionField& field, const MotionField& raw);

  CameraForSize camera_;
  OdometryRunParams params_;
  std::string source_;
  std::optional<CameraSetup> setup_;
  std::optional<FieldRectifier> rectifier_;
  std::optional<LookupTable> ideal_lut_;
  std::optional<OdometryPipeline> pipeline_;
  std::optional<PlanarEstimator> uses_meter_;
  std::vector<PlanarVectorUse> uses_;
  SearchLimitMonitor limit_;
  OdometryRunFrame out_;
  std::int64_t frames_ = 0;
  Pose2 pose_{};
  double distance_m_ = 0.0;
  double turn_rad_ = 0.0;
};

/// How a pipeline's vectors were measured, for a run's summary ("vectors: N decoded, ...").
[[nodiscard]] MVNAV_API std::string refine_summary(const OdometryPipeline& pipeline);

/// The bias that would have made a run's measured value (a distance or an angle) its true
/// one: calibrate_bias() times the bias in use. nullopt when the run cannot tell: a zero
/// measurement, or one of the other sign than the truth.
[[nodiscard]] MVNAV_API std::optional<double> corrected_bias(double measured, double truth, double bias_in_use);

/// The calibration of a thesis run over a known distance or turn (mvnav-odom's
/// --calibrate-distance-cm and --calibrate-angle-deg): for each truth given, one line to
/// `print`, "calibration: measured .. cm, true .. cm -> --fw-bias = B (setup file: fw-bias =
/// B)" (bw-bias for a backward run, turn-bias for a turn), in the tools' flag and setup-file
/// names; nothing without a truth. Throws ConfigError naming the flag for a planar run (it
/// takes no biases) and when the run cannot tell (corrected_bias), after printing the lines
/// before it.
MVNAV_API void report_bias_calibration(const OdometryRun& run, std::optional<double> true_distance_cm,
                                       std::optional<double> true_angle_deg,
                                       const std::function<void(const std::string&)>& print);

}  // namespace mvnav
