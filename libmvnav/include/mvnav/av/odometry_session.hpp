#pragma once
/// @file odometry_session.hpp  The odometry of one recorded stream as mvnav-odom runs it:
/// the decoded vectors through an OdometryRun (mvnav/odometry_run.hpp) or, when the
/// pictures are re-encoded, through an IntervalOdometry (interval_odometry.hpp). The caller
/// reads the stream and gets every recorded frame through a sink. Not thread-safe.
#include "mvnav/av/interval_encoder.hpp"
#include "mvnav/av/interval_odometry.hpp"
#include "mvnav/export.hpp"
#include "mvnav/image.hpp"
#include "mvnav/motion_field.hpp"
#include "mvnav/odometry_run.hpp"

#include <optional>
#include <string>

namespace mvnav::av {

/// The stream as the session needs to know it before its first frame.
struct StreamInfo {
  std::string source;        ///< names the stream in messages
  int width_px = 0;          ///< frame size (0 = unknown, e.g. a log not read yet)
  int height_px = 0;
  double frame_rate_hz = 0;  ///< 0 = unknown
  std::string codec_name;    ///< FFmpeg's name of a video's codec; empty for a log
};

struct OdometrySessionParams {
  /// run.search_range_px: the stream encoder's search range, px; 0 = by codec
  /// (known_search_range_px). The session replaces it when it re-encodes.
  OdometryRunParams run{};
  /// Re-encode the pictures with these options; their frame size (the stream's, cropped to
  /// even), frame rate and evaluated area (the method's) are the session's.
  std::optional<IntervalEncoderOptions> reencode{};
};

class MVNAV_API OdometrySession {
 public:
  using StepSink = IntervalOdometry::StepSink;

  /// `camera` makes the camera from the first frame's size. Throws ConfigError for invalid
  /// params (and as IntervalEncoder).
  OdometrySession(CameraForSize camera, const OdometrySessionParams& params, const StreamInfo& stream);

  /// The next decoded frame and its luma (nullptr for a log; needed to re-encode).
  void push(const MotionField& raw, const GrayImage* picture, const StepSink& sink);
  /// The end of the stream. Throws FormatError naming the source when it held no frames.
  void finish(const StepSink& sink);

  [[nodiscard]] const OdometryRun& run() const noexcept { return run_; }
  [[nodiscard]] OdometryRun& run() noexcept { return run_; }
  [[nodiscard]] bool reencodes() const noexcept { return interval_.has_value(); }
  /// The re-encoding's part of a summary line (IntervalOdometry::summary); empty without.
  [[nodiscard]] std::string reencode_summary(std::int64_t camera_frames) const;

 private:
  std::string source_;
  OdometryRun run_;
  std::optional<IntervalOdometry> interval_;
  GrayImage no_picture_;
};

}  // namespace mvnav::av
