#pragma once
/// @file cliff_pictures.hpp  mvnav-cliff's pictures: the --overlay (video) and --snapshot /
/// --snapshot-every (PNG) flags, for the library's picture thread (mvnav/viz/watch_pictures.hpp:
/// it never delays a decision; frames it cannot keep up with are left out and counted).
#include "snapshot_options.hpp"

#include "mvnav/viz/cliff_pictures.hpp"

#include <CLI/CLI.hpp>

#include <memory>
#include <string>

namespace mvnav::tools {

/// The picture flags (same names as mvnav-odom's).
struct CliffPictureFlags : SnapshotFlags {
  std::string overlay;    ///< --overlay FILE.mp4
  int overlay_scale = 0;  ///< --overlay-scale K (0 = auto)

  [[nodiscard]] bool any() const noexcept { return !overlay.empty() || wants_snapshots(); }
};

/// Adds the flags (group "Pictures").
void add_cliff_picture_flags(CLI::App& app, CliffPictureFlags& flags);

/// The library's picture parameters from the flags.
[[nodiscard]] viz::CliffPictureParams picture_params(const CliffPictureFlags& flags);
/// Where the pictures go: the --overlay video and the snapshots named by the flags.
[[nodiscard]] std::unique_ptr<viz::PictureSink> picture_files(const CliffPictureFlags& flags,
                                                              const std::string& input_path, double frame_rate_hz);

}  // namespace mvnav::tools
