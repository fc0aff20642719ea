#pragma once
/// @file cliff_pictures.hpp  Pictures of a live precipice watch: the cliff overlay
/// (cliff_overlay.hpp) of frames handed over, as an overlay video and as stills of chosen
/// frames, painted off the safety path.
///
/// The decision loop never waits for a picture: submit() hands a frame to a picture thread
/// through a small drop-oldest queue and returns. That thread paints and passes the result
/// to a PictureSink (mvnav::av encodes; a test records). When it falls behind, frames are
/// dropped and counted, frames asked for as stills last, and it runs at a lower priority
/// (nice 10 on Linux), which the sink's own threads inherit.
#include "mvnav/camera.hpp"
#include "mvnav/export.hpp"
#include "mvnav/image.hpp"
#include "mvnav/motion_field.hpp"
#include "mvnav/precipice.hpp"
#include "mvnav/viz/canvas.hpp"
#include "mvnav/viz/overlay.hpp"
#include "mvnav/vodometry.hpp"

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace mvnav::viz {

/// Where painted pictures go. Called from the picture thread only; an exception ends the
/// pictures (CliffPictureOutcome::error) but never the watch.
class MVNAV_API PictureSink {
 public:
  virtual ~PictureSink() = default;
  /// Appends `frame` to the video (all frames have the first one's size).
  virtual void video_frame(const RgbImage& frame) = 0;
  /// Writes the picture of frame `frame_index` as a still; returns the file written.
  virtual std::string still(std::int64_t frame_index, const RgbImage& picture) = 0;
  /// Completes the video; returns its file, "" when no frame was written.
  virtual std::string finish_video() = 0;
  /// Drops a video that cannot be completed (after a write error).
  virtual void abandon_video() noexcept = 0;
};

struct CliffPictureParams {
  bool video = false;                   ///< every frame handed over also goes to the video
  std::vector<std::int64_t> snapshots;  ///< frames wanted as stills (display order, from 0)
  std::int64_t snapshot_every = 0;      ///< and every K-th frame: 0, K, 2K, ... (0 = none)
  OverlayStyle style{};                 ///< the overlay's style (scale; status bars are added)
  std::size_t queue_frames = 3;         ///< frames waiting for the picture thread (>= 1)

  [[nodiscard]] bool any() const noexcept { return video || !snapshots.empty() || snapshot_every > 0; }
};

/// One frame's data for the picture thread (moved in; the decision loop keeps nothing).
struct CliffPictureFrame {
  MotionField field;
  GrayImage luma;                 ///< empty: no picture (a flat background)
  Classification classification;  ///< the odometry's per-vector records
  OdometryOverlayText text{};
  PrecipiceReport report{};
};

/// What the picture thread did.
struct CliffPictureStats {
  std::int64_t submitted = 0;       ///< frames handed over
  std::int64_t overlay_frames = 0;  ///< frames passed to the video
  std::int64_t dropped = 0;         ///< frames dropped because the picture thread was behind
  std::int64_t snapshots = 0;       ///< stills written
  double paint_median_ms = 0.0;     ///< picture thread time per frame (paint and the sink's calls)
};

/// A still that was asked for and not written.
struct SnapshotProblem {
  enum class Kind : std::uint8_t {
    kPastEnd,       ///< after the last frame offered
    kDropped,       ///< the picture thread fell behind
    kNotDelivered,  ///< never offered: the source dropped it before the decision loop
  };
  std::int64_t frame = 0;
  Kind kind = Kind::kNotDelivered;
};

/// What finish() found.
struct CliffPictureOutcome {
  std::string error;                      ///< the first failure of the sink ("" = none)
  std::vector<SnapshotProblem> problems;  ///< by frame, ascending
  std::vector<std::string> written;       ///< files written: stills as painted, then the video
  std::int64_t last_frame = -1;           ///< the last frame offered (-1: none)
};

class MVNAV_API CliffPictures {
 public:
  /// Starts the picture thread for frames of this camera (as analysed: the ideal one) and
  /// precipice layout. Throws ConfigError for a bad style or queue size.
  CliffPictures(const CliffPictureParams& params, std::unique_ptr<PictureSink> sink, const CameraSetup& setup,
                const PrecipiceLayout& layout, double eval_top_fraction);
  /// Stops the thread after the queued frames (as finish()).
  ~CliffPictures();
  CliffPictures(const CliffPictures&) = delete;
  CliffPictures& operator=(const CliffPictures&) = delete;

  /// True when frame `index` should be handed over (always with a video; else stills only).
  [[nodiscard]] bool wants(std::int64_t index) const noexcept;
  /// Hands one frame to the picture thread. Never blocks on painting or the sink.
  void submit(CliffPictureFrame&& frame);
  /// The decision loop's call for every frame, after its decision: records the frame as
  /// seen and, when wanted, submits it (moves `luma` out; copies the rest). `totals` has
  /// this frame's step applied.
  void offer(const MotionField& field, GrayImage& luma, const OdometryStep& step, const Classification* classification,
             const PrecipiceReport& report, const VOdometry& totals);
  /// Waits for the queued frames, completes the video, and reports. Idempotent.
  CliffPictureOutcome finish();

  [[nodiscard]] CliffPictureStats stats() const;

 private:
  struct Worker;
  std::unique_ptr<Worker> worker_;
};

}  // namespace mvnav::viz
