#pragma once
/// @file cliff_pictures.hpp  mvnav-cliff's pictures: --overlay (video) and --snapshot /
/// --snapshot-every (PNG) of the cliff overlay (mvnav/viz/cliff_overlay.hpp).
///
/// The safety path never waits for a picture: the frame loop hands each frame's data to a
/// picture thread through a small drop-oldest queue (submit() never blocks); that thread
/// paints and feeds the VideoWriter (background encoding). When it falls behind, overlay
/// frames are dropped and counted (frames asked for as snapshots are dropped last), and the
/// picture thread runs at a lower priority (nice 10). A file read at full speed (no
/// --realtime) therefore gets only the frames the picture thread had time for; with
/// --realtime (or a camera) every frame is painted unless the machine is overloaded.
#include "mvnav/av/live_source.hpp"
#include "mvnav/camera.hpp"
#include "mvnav/image.hpp"
#include "mvnav/motion_field.hpp"
#include "mvnav/precipice.hpp"
#include "mvnav/viz/overlay.hpp"
#include "mvnav/vodometry.hpp"

#include "snapshot_options.hpp"

#include <CLI/CLI.hpp>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace mvnav::tools {

/// The picture flags (same names as mvnav-odom's).
struct CliffPictureFlags : SnapshotFlags {
  std::string overlay;                  ///< --overlay FILE.mp4
  int overlay_scale = 0;                ///< --overlay-scale K (0 = auto)

  [[nodiscard]] bool any() const noexcept { return !overlay.empty() || wants_snapshots(); }
};

/// Adds the flags (group "Pictures").
void add_cliff_picture_flags(CLI::App& app, CliffPictureFlags& flags);

/// One frame's data for the picture thread (moved in; the frame loop keeps nothing).
struct CliffPictureFrame {
  MotionField field;
  GrayImage luma;                 ///< empty: no picture (a flat background)
  Classification classification;  ///< the odometry's per-vector records
  viz::OdometryOverlayText text{};
  PrecipiceReport report{};
};

/// What the picture thread did.
struct CliffPictureStats {
  std::int64_t submitted = 0;       ///< frames handed over
  std::int64_t overlay_frames = 0;  ///< frames written to the overlay video
  std::int64_t dropped = 0;         ///< frames dropped because the picture thread was behind
  std::int64_t snapshots = 0;       ///< PNGs written
  double paint_median_ms = 0.0;     ///< picture thread time per frame (paint, convert, hand to the encoder, PNG)
};

class CliffPictures {
 public:
  /// Checks the flags (ConfigError; OutputError for a missing --snapshot-dir).
  CliffPictures(const CliffPictureFlags& flags, const std::string& input_path);
  ~CliffPictures();
  CliffPictures(const CliffPictures&) = delete;
  CliffPictures& operator=(const CliffPictures&) = delete;

  [[nodiscard]] bool active() const noexcept { return flags_.any(); }
  /// Starts the picture thread for frames of this camera and precipice layout.
  void start(const CameraSetup& setup, const PrecipiceLayout& layout, double eval_top_fraction, double frame_rate_hz);
  /// True when frame `index` should be handed over (always with --overlay; else snapshots only).
  [[nodiscard]] bool wants(std::int64_t index) const noexcept;
  /// Hands one frame to the picture thread. Never blocks on painting or encoding.
  void submit(CliffPictureFrame&& frame);
  /// The frame loop's call, after the decision and its CSV row, for every frame: records
  /// the frame as seen and, when wanted, submits it (moves `frame.luma` out; copies the
  /// field, the classification and the report). `totals` has this frame's step applied.
  void offer(av::LiveFrame& frame, const OdometryStep& step, const Classification* classification,
             const PrecipiceReport& report, const VOdometry& totals);
  /// Waits for the picture thread, completes the video. Throws OutputError when a picture
  /// could not be written or a snapshot frame was dropped, FormatError when a snapshot frame
  /// was past the end of the run (the last frame offer()ed).
  void finish();
  /// finish() for runs that end in an error or a stop: writes what was painted, reports
  /// problems as warnings on stderr instead of throwing.
  void finish_quietly() noexcept;
  /// One line for the run's summary ("" without pictures).
  [[nodiscard]] std::string summary() const;

  [[nodiscard]] CliffPictureStats stats() const;
  /// Files written (for the summary).
  [[nodiscard]] const std::vector<std::string>& written() const noexcept { return written_; }

 private:
  struct Worker;
  CliffPictureFlags flags_;
  std::string input_path_;
  std::unique_ptr<Worker> worker_;
  std::vector<std::string> written_;
  std::int64_t last_frame_ = -1;
};

}  // namespace mvnav::tools
