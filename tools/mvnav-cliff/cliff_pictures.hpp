#pragma once
/// @file cliff_pictures.hpp  mvnav-cliff's pictures: the --overlay (video) and --snapshot /
/// --snapshot-every (PNG) flags, handed to the library's picture thread
/// (mvnav/viz/cliff_pictures.hpp: it never delays a decision; frames it cannot keep up with
/// are left out and counted), and its outcome as the tool's errors, warnings and summary.
#include "snapshot_options.hpp"

#include "mvnav/av/live_source.hpp"
#include "mvnav/cliff_watch.hpp"
#include "mvnav/viz/cliff_pictures.hpp"

#include <CLI/CLI.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace mvnav::tools {

/// The picture flags (same names as mvnav-odom's).
struct CliffPictureFlags : SnapshotFlags {
  std::string overlay;    ///< --overlay FILE.mp4
  int overlay_scale = 0;  ///< --overlay-scale K (0 = auto)

  [[nodiscard]] bool any() const noexcept { return !overlay.empty() || wants_snapshots(); }
};

/// Adds the flags (group "Pictures").
void add_cliff_picture_flags(CLI::App& app, CliffPictureFlags& flags);

class CliffPictures {
 public:
  /// Checks the flags (ConfigError; OutputError for a missing --snapshot-dir).
  CliffPictures(const CliffPictureFlags& flags, std::string input_path);

  [[nodiscard]] bool active() const noexcept { return flags_.any(); }
  /// Starts the picture thread for the watch's camera and layout.
  void start(const CliffWatch& watch, double frame_rate_hz);
  /// After each frame's decision and row: hands the frame over when wanted (moves its luma out).
  void offer(av::LiveFrame& frame, const OdometryStep& step, const CliffWatch& watch, const PrecipiceReport& report);
  /// Completes the pictures. Throws OutputError when a picture could not be written or a
  /// snapshot frame was dropped, FormatError when a snapshot frame was past the run's end.
  void finish();
  /// finish() for runs that end in an error or a stop: problems become warnings on stderr.
  void finish_quietly() noexcept;
  /// One line for the run's summary ("" without pictures).
  [[nodiscard]] std::string summary() const;

 private:
  [[nodiscard]] std::string message(const viz::SnapshotProblem& p, std::int64_t last_frame) const;
  CliffPictureFlags flags_;
  std::string input_path_;
  std::optional<viz::CliffPictures> pictures_;
  std::vector<std::string> written_;
};

}  // namespace mvnav::tools
