#pragma once
/// @file odometry_pictures.hpp  The pictures of an odometry run: which frames are painted (all
/// of them for an overlay video, chosen ones as snapshots), their overlay (overlay.hpp), and
/// the path for the trajectory map (svg.hpp). Drawing only: the caller writes the images
/// (e.g. mvnav::av::PictureFiles). Not thread-safe.
#include "mvnav/camera.hpp"
#include "mvnav/export.hpp"
#include "mvnav/image.hpp"
#include "mvnav/motion_field.hpp"
#include "mvnav/odometry_run.hpp"
#include "mvnav/planar.hpp"
#include "mvnav/pose2.hpp"
#include "mvnav/viz/canvas.hpp"
#include "mvnav/viz/overlay.hpp"
#include "mvnav/viz/svg.hpp"
#include "mvnav/vodometry.hpp"

#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace mvnav::viz {

/// One frame's odometry state, as the pictures need it.
struct OdometryPictureFrame {
  const MotionField* field = nullptr;
  const GrayImage* luma = nullptr;                 ///< nullptr: no picture (a flat background)
  const Classification* classification = nullptr;  ///< nullptr for methods without votes
  OdometryOverlayText text{};
  /// The planar method: what its fit made of each vector (drawn as inliers and outliers).
  const std::vector<PlanarVectorUse>* planar_uses = nullptr;
  MotionClass planar_dominant = MotionClass::kStop;
};

/// The overlay panel's text of one frame: `field`'s index, time and type, the row's step
/// and totals, the step's `status`.
[[nodiscard]] MVNAV_API OdometryOverlayText overlay_text(const MotionField& field, StepStatus status, const OdometryRow& row);

/// The picture frame of a recorded run frame (mvnav/odometry_run.hpp) and its picture.
[[nodiscard]] MVNAV_API OdometryPictureFrame picture_frame(const OdometryRunFrame& frame, const GrayImage* luma);

/// Which pictures a run makes.
struct OdometryPicturesParams {
  bool video = false;                    ///< every frame is painted, for an overlay video
  std::vector<std::int64_t> snapshots;   ///< frame indices painted as stills
  std::int64_t snapshot_every = 0;       ///< and every k-th frame index (0 = none)
  /// Upscale factor (0 = auto: x1 with a video, whose encoding cost grows with the pixels;
  /// about 640 px wide for snapshots alone).
  int scale = 0;
  bool map = false;                      ///< collect the path for the trajectory map

  [[nodiscard]] bool wants_frames() const noexcept {
    return video || !snapshots.empty() || snapshot_every > 0;
  }
};

class MVNAV_API OdometryPictures {
 public:
  explicit OdometryPictures(const OdometryPicturesParams& params);

  [[nodiscard]] bool wants_frames() const noexcept { return params_.wants_frames(); }

  /// What add() painted: the canvas (nullptr when the frame is not wanted), and whether the
  /// frame is a snapshot (else it is for the video only).
  struct Painted {
    const RgbImage* canvas = nullptr;
    bool snapshot = false;
  };
  /// Called once per frame after the odometry update: records its pose for the map and
  /// paints it when wanted. `setup` is the camera the field is in, `eval_top_fraction` the
  /// odometry's evaluated area. The canvas is valid until the next call.
  Painted add(const OdometryPictureFrame& frame, const CameraSetup& setup, double eval_top_fraction);

  /// Snapshot frames not seen so far (ascending).
  [[nodiscard]] const std::set<std::int64_t>& missing_snapshots() const noexcept { return pending_snapshots_; }
  /// Throws FormatError naming the first snapshot frame `input` did not have (the tools'
  /// --snapshot) and its frame range; nothing when every one was taken.
  void check_snapshots_taken(const std::string& input) const;
  /// The index of the last frame added (-1 before any).
  [[nodiscard]] std::int64_t last_frame_index() const noexcept { return last_frame_index_; }
  /// The trajectory map of the path so far (start pose first) against `truth` (may be
  /// empty); nullopt without `map` or before the first frame.
  [[nodiscard]] std::optional<std::string> map_svg(const std::string& title, const std::vector<Pose2>& truth) const;

 private:
  OdometryPicturesParams params_;
  std::set<std::int64_t> pending_snapshots_;
  std::optional<OdometryOverlay> overlay_;
  RgbImage canvas_;
  std::vector<Pose2> path_;
  std::int64_t last_frame_index_ = -1;
};

}  // namespace mvnav::viz
