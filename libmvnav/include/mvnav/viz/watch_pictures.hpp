#pragma once
/// @file watch_pictures.hpp  The pictures of one precipice watch's run: CliffPictures
/// (cliff_pictures.hpp) started for the watch's camera and layout, fed each decided frame,
/// finished once, with the outcome kept for the run's summary. Call from the watch's thread.
#include "mvnav/cliff_watch.hpp"
#include "mvnav/export.hpp"
#include "mvnav/viz/cliff_pictures.hpp"

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace mvnav::viz {

/// How messages name a run's snapshot requests, the way to pace its input, and the input.
struct SnapshotWording {
  std::string request = "snapshot";  ///< e.g. the flag that asked for the stills
  std::string pace = "pacing";       ///< what paces the input like a camera
  std::string input;                 ///< the input's name
};

/// Why a still that was asked for is missing, one line: "<request> N: '<input>' has no such
/// frame (the run's frames are 0..L)", or that the picture thread or the live input dropped it.
[[nodiscard]] MVNAV_API std::string describe(const SnapshotProblem& problem, std::int64_t last_frame,
                                             const SnapshotWording& wording);

class MVNAV_API WatchPictures {
 public:
  /// Starts the picture thread for `watch`'s camera and layout (throws as CliffPictures).
  WatchPictures(const CliffPictureParams& params, std::unique_ptr<PictureSink> sink, const CliffWatch& watch);

  /// After each frame's decision: hands the frame over when wanted (moves `luma` out).
  void offer(const MotionField& field, GrayImage& luma, const OdometryStep& step, const CliffWatch& watch,
             const PrecipiceReport& report);
  /// Waits for the picture thread and completes the files; later calls return the first
  /// call's outcome.
  const CliffPictureOutcome& finish();
  /// finish() for a run that ended well: throws OutputError "pictures: ..." when the sink
  /// failed, FormatError for a still past the run's end (the request was wrong), OutputError
  /// for one that was dropped.
  void finish_or_throw(const SnapshotWording& wording);
  /// finish() for a run that ended early: its problems as lines ("pictures: ..." and
  /// describe()'s), never throwing.
  [[nodiscard]] std::vector<std::string> finish_warnings(const SnapshotWording& wording) noexcept;
  /// picture_summary() of the run so far (the files once finished).
  [[nodiscard]] std::string summary() const;

 private:
  CliffPictures pictures_;
  std::optional<CliffPictureOutcome> outcome_;
};

/// "pictures: N overlay frames, K snapshots, D frames left out (picture thread behind),
/// painting median X ms/frame" and, when files were written, "; wrote FILE, FILE".
[[nodiscard]] MVNAV_API std::string picture_summary(const CliffPictureStats& stats,
                                                    const std::vector<std::string>& written);

}  // namespace mvnav::viz
