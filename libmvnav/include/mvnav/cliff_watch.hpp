#pragma once
/// @file cliff_watch.hpp  One camera's precipice watch, frame by frame: the vectors of a
/// camera as mounted -> its ideal camera (rectify.hpp) -> the odometry step (planar, or the
/// thesis' classifier) -> PrecipiceDetector -> the visual odometry of the run. What
/// mvnav-cliff decides on every frame (av/live_cliff_watch.hpp runs it on a live source).
///
/// Pure: the caller decodes, keeps the clock and passes times in. One object per stream;
/// not thread-safe.
#include "mvnav/camera.hpp"
#include "mvnav/export.hpp"
#include "mvnav/motion_field.hpp"
#include "mvnav/pipeline.hpp"
#include "mvnav/planar.hpp"
#include "mvnav/precipice.hpp"
#include "mvnav/rectify.hpp"
#include "mvnav/vodometry.hpp"

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace mvnav {

/// What a precipice watch asks of the robot it protects (mvnav::pioneer::RobotLink is one).
/// Called from the watch's thread only.
class MVNAV_API WatchedRobot {
 public:
  virtual ~WatchedRobot() = default;
  /// Before each decision: keep-alive and wheel odometry. Throws when the link is lost.
  virtual void service() = 0;
  /// Driving forward as commanded (the detector then treats missing data as danger).
  [[nodiscard]] virtual bool commanded_forward() const = 0;
  /// Stops the robot at once for a PANIC; idempotent. `near_view_m`: the nearest floor the
  /// camera sees, from its foot point. @return true when E_STOP was sent.
  virtual bool panic_stop(double near_view_m) = 0;
  /// The first frame arrived and raised no PANIC: drive (no-op for a robot only to be stopped).
  virtual void start_driving() = 0;
  /// Stops the robot now (an interrupted run), best effort; no-op when already stopped.
  virtual void stop() noexcept = 0;
  /// The robot's own odometry next to the watch's visual one, one row of a log kept beside
  /// the watch's (no line end); "" when it keeps none.
  [[nodiscard]] virtual std::string log_row(std::int64_t /*frame*/, double /*time_s*/,
                                            const VOdometry& /*visual*/) const {
    return {};
  }
};

struct CliffWatchParams {
  OdometryMethod method = OdometryMethod::kPlanar;
  /// The thesis method's parameters; also those of the run's visual odometry (odometry()).
  VOdometryParams thesis{};
  PrecipiceParams precipice{};
  /// Thesis method: keep each frame's per-vector records (classification()), for pictures.
  bool thesis_debug = false;
};

/// Counts of a watch's decisions.
struct CliffWatchCounts {
  std::int64_t frames = 0;             ///< frames decided
  std::int64_t panics = 0;             ///< PANIC decisions, stalls included
  std::int64_t first_panic_frame = -1; ///< frame index of the first PANIC (-1: none)
};

class MVNAV_API CliffWatch {
 public:
  /// `setup` is the camera as mounted, of the frames' size. The planar fit uses exact
  /// vector positions when the camera is not ideal (its fields are rectified). Throws
  /// ConfigError for an invalid setup or params.
  CliffWatch(const CameraSetup& setup, const CliffWatchParams& params);

  /// The odometry step of the next frame in display order (valid until the next call).
  /// `raw` must stay alive until decide().
  const OdometryStep& estimate(const MotionField& raw);
  /// The detector's decision on the frame last estimated, counted; its step joins odometry().
  /// Precondition: estimate() was called since the last decide().
  const PrecipiceReport& decide(const PrecipiceContext& context);
  /// No frame yet at `now_s` (the frames' clock): the fail-safe PANIC when the next frame is
  /// overdue (counted), else nothing. See PrecipiceDetector::overdue.
  [[nodiscard]] std::optional<PrecipiceReport> overdue(double now_s, const PrecipiceContext& context);
  /// When the next frame becomes overdue on the frames' clock (infinity: never).
  [[nodiscard]] double overdue_at_s(const PrecipiceContext& context) const noexcept {
    return detector_.overdue_at_s(context);
  }

  [[nodiscard]] const CliffWatchCounts& counts() const noexcept { return counts_; }
  [[nodiscard]] const PrecipiceReport& last_report() const noexcept { return detector_.last_report(); }
  /// The run's visual odometry (every decided frame's step).
  [[nodiscard]] const VOdometry& odometry() const noexcept { return visual_; }
  /// The thesis classifier's records of the last frame (planar: nullptr).
  [[nodiscard]] const Classification* classification() const noexcept;
  /// The ideal camera's table (what the estimators, the detector and pictures use).
  [[nodiscard]] const LookupTable& lut() const noexcept { return thesis_.lut(); }
  [[nodiscard]] const PrecipiceLayout& layout() const noexcept { return detector_.layout(); }
  /// Floor distance of the ideal camera's bottom image row from its foot point, m.
  [[nodiscard]] double near_view_m() const noexcept { return thesis_.lut().geometry().bottom_distance_m; }
  /// Top of the evaluated area of the method, as a fraction of the frame height.
  [[nodiscard]] double eval_top_fraction() const noexcept;
  [[nodiscard]] const CliffWatchParams& params() const noexcept { return params_; }

 private:
  void count(const PrecipiceReport& r) noexcept;
  CliffWatchParams params_;
  FieldRectifier rectifier_;
  PlanarEstimator planar_;
  VOdometryEstimator thesis_;
  PrecipiceDetector detector_;
  VOdometry visual_;
  StepDebug debug_;
  const MotionField* field_ = nullptr;  // the last estimated frame, in the ideal camera
  OdometryStep step_{};
  CliffWatchCounts counts_;
};

/// The CSV of a watch's decisions, one row each (mvnav-cliff's output): the header, no line end.
[[nodiscard]] MVNAV_API const char* cliff_csv_header() noexcept;
/// One row, no line end: frame, time_s (6 decimals), motion, the three flags as 0/1, state,
/// reason, latency_ms (3 decimals).
[[nodiscard]] MVNAV_API std::string format_cliff_row(std::int64_t frame, double time_s, std::string_view motion,
                                           const PrecipiceReport& report, double latency_ms);
/// The row that ends the CSV of a run whose input was lost mid-run: `frame` (the one that
/// never came), motion LOST, the last report's watching and warning, PANIC for "input lost".
[[nodiscard]] MVNAV_API std::string format_cliff_lost_row(std::int64_t frame, double time_s,
                                                          const PrecipiceReport& last, double latency_ms);

}  // namespace mvnav
