#pragma once
/// @file pictures.hpp  mvnav-odom's pictures: --overlay (video), --snapshot/--snapshot-every
/// (PNG), --plot (SVG trajectory map, optionally with --truth). What is painted is
/// mvnav::viz::OdometryPictures, the files mvnav::av::PictureFiles; this maps the flags.
#include "mvnav/av/picture_files.hpp"
#include "mvnav/camera.hpp"
#include "mvnav/image.hpp"
#include "mvnav/odometry_run.hpp"
#include "mvnav/pose2.hpp"
#include "mvnav/viz/odometry_pictures.hpp"

#include "snapshot_options.hpp"

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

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

class Pictures {
 public:
  /// Checks the flags against the input. Throws ConfigError (e.g. overlay of a log input).
  /// Reads --truth now, so a bad truth file fails before any output (FormatError/IoError).
  Pictures(const PictureFlags& flags, const std::string& input_path, bool input_is_video);

  /// One recorded frame and its picture (empty for a log); `setup` the camera its field is
  /// in, `eval_top_fraction` the odometry's evaluated area, `frame_rate_hz` the input's.
  void add(const OdometryRunFrame& frame, const GrayImage& picture, const CameraSetup& setup,
           double eval_top_fraction, double frame_rate_hz);
  /// Completes the overlay, writes the plot. Throws FormatError when a requested snapshot
  /// frame was not in the input, OutputError when a file cannot be written.
  void finish();

 private:
  PictureFlags flags_;
  std::string input_path_;
  viz::OdometryPictures pictures_;
  av::PictureFiles files_;
  std::vector<Pose2> truth_;
};

}  // namespace mvnav::tools
