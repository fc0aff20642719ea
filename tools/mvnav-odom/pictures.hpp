#pragma once
/// @file pictures.hpp  mvnav-odom's pictures: --overlay (video), --snapshot/--snapshot-every
/// (PNG), --plot (SVG trajectory map, optionally with --truth). The drawing is mvnav::viz,
/// the encoding mvnav::av; this file only wires them to the tool's frame loop.
#include "mvnav/camera.hpp"
#include "mvnav/image.hpp"
#include "mvnav/motion_field.hpp"
#include "mvnav/pose2.hpp"
#include "mvnav/viz/overlay.hpp"
#include "mvnav/vodometry.hpp"

#include "snapshot_options.hpp"

#include <CLI/CLI.hpp>

#include <cstdint>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace mvnav::av {
class VideoWriter;
}

namespace mvnav::tools {

/// The picture flags.
struct PictureFlags : SnapshotFlags {
  std::string overlay;                  ///< --overlay FILE.mp4
  std::string plot;                     ///< --plot FILE.svg
  std::string truth;                    ///< --truth FILE.csv
  int overlay_scale = 0;                ///< --overlay-scale K (0 = auto)

  [[nodiscard]] bool wants_frames() const noexcept {
    return !overlay.empty() || wants_snapshots();
  }
  [[nodiscard]] bool any() const noexcept { return wants_frames() || !plot.empty(); }
};

/// Adds the flags (group "Pictures").
void add_picture_flags(CLI::App& app, PictureFlags& flags);

/// One frame's odometry state, as the pictures need it.
struct PictureFrame {
  const MotionField* field = nullptr;
  const GrayImage* luma = nullptr;               ///< nullptr without pictures (log input)
  const Classification* classification = nullptr;  ///< nullptr for methods without votes
  viz::OdometryOverlayText text{};
  /// The planar method: what its fit made of each vector (drawn as inliers and outliers).
  const std::vector<PlanarVectorUse>* planar_uses = nullptr;
  MotionClass planar_dominant = MotionClass::kStop;
};

/// The overlay panel's text of one frame (distances m, angles rad; pose of the rotation centre).
[[nodiscard]] viz::OdometryOverlayText overlay_text(const MotionField& field, StepStatus status, MotionClass motion,
                                                    int valid_blocks, double step_m, double step_rad, double distance_m,
                                                    double turn_rad, const Pose2& pose);

/// Collects poses and paints the requested pictures while the tool runs; finish() writes
/// the plot and checks every requested snapshot was written.
class Pictures {
 public:
  /// Checks the flags against the input. Throws ConfigError (e.g. overlay of a log input).
  /// Reads --truth now, so a bad truth file fails before any output (FormatError/IoError).
  Pictures(const PictureFlags& flags, const std::string& input_path, bool input_is_video);
  ~Pictures();
  Pictures(const Pictures&) = delete;
  Pictures& operator=(const Pictures&) = delete;

  /// True when frames must come with their luma (overlay or snapshots).
  [[nodiscard]] bool wants_frames() const noexcept { return flags_.wants_frames(); }

  /// Called once per frame after the odometry update. `setup` is the camera in use,
  /// `eval_top_fraction` the odometry's evaluated area; frame_rate_hz the input's.
  void add(const PictureFrame& frame, const CameraSetup& setup, double eval_top_fraction, double frame_rate_hz);

  /// Finishes the overlay video, writes the plot. Throws FormatError when a requested
  /// snapshot frame was not in the input, OutputError when a file cannot be written.
  void finish();

  /// Files written (for the summary line).
  [[nodiscard]] const std::vector<std::string>& written() const noexcept { return written_; }

 private:
  void paint(const PictureFrame& frame);
  std::string snapshot_path(std::int64_t frame) const;

  PictureFlags flags_;
  std::string input_path_;
  std::set<std::int64_t> pending_snapshots_;
  std::optional<viz::OdometryOverlay> overlay_;
  std::unique_ptr<av::VideoWriter> video_;
  viz::RgbImage canvas_;
  std::vector<Pose2> path_;
  std::vector<Pose2> truth_;
  std::vector<std::string> written_;
  std::int64_t frames_ = 0;
  std::int64_t last_frame_index_ = -1;
};

}  // namespace mvnav::tools
