#pragma once
/// @file pipeline.hpp  The default odometry path of one stream, one call per decoded frame:
/// decoded vectors -> one displayed frame of motion each, measured on the pictures
/// (vector_refine.hpp) -> the ideal camera (rectify.hpp) -> the planar (or thesis) step ->
/// pose; slow frames measured over a longer baseline (long_baseline.hpp). What `mvnav-odom
/// FILE` runs; pure (the caller decodes), one object per stream, not thread-safe.
#include "mvnav/camera.hpp"
#include "mvnav/export.hpp"
#include "mvnav/image.hpp"
#include "mvnav/long_baseline.hpp"
#include "mvnav/motion_field.hpp"
#include "mvnav/planar.hpp"
#include "mvnav/pose2.hpp"
#include "mvnav/vector_refine.hpp"
#include "mvnav/vodometry.hpp"

#include <cstdint>
#include <deque>
#include <optional>
#include <string_view>

namespace mvnav {

enum class OdometryMethod : std::uint8_t {
  kPlanar,  ///< robust rigid fit of the floor-projected vectors (planar.hpp)
  kThesis,  ///< the thesis' majority-vote classifier and lookup table (vodometry.hpp)
};
/// "planar" or "thesis" as a person typed it; throws ConfigError "<label> <name>: expected
/// planar or thesis" for anything else.
[[nodiscard]] MVNAV_API OdometryMethod parse_odometry_method(std::string_view name, std::string_view label);

/// Which path a frame's step took.
enum class StepPath : std::uint8_t {
  kDecoded,       ///< the decoded vectors, divided by their reference distance (no pictures)
  kRefined,       ///< vectors measured on the decoded pictures
  kLongBaseline,  ///< a slow frame measured against a picture several frames back
  kAnchor,        ///< an I/P frame after B-frames measured against the previous I/P picture
};
[[nodiscard]] MVNAV_API const char* to_string(StepPath path) noexcept;

struct MVNAV_API OdometryPipelineParams {
  OdometryMethod method = OdometryMethod::kPlanar;
  PlanarParams planar{};
  VOdometryParams thesis{};
  /// refine.iterations 0: the decoded vectors alone, exactly as a log of them is analysed.
  RefineParams refine{};
  /// Longest baseline of a slow frame, frames (planar method, with pictures); 0 or 1: off.
  int max_baseline_frames = 12;
  /// Thesis method: keep each frame's classification and per-vector records (PipelineFrame::debug).
  bool thesis_debug = false;
  /// Throws ConfigError naming the field.
  void validate() const;
};

/// The pipeline params of `method` from the thesis params a caller sets (as the tools' flags
/// do): the planar fit takes their drop_leaving_blocks, and their evaluated area only when it
/// was changed from its default (the planar fit's own default uses more of the image).
[[nodiscard]] MVNAV_API OdometryPipelineParams odometry_pipeline_params(OdometryMethod method,
                                                                        const VOdometryParams& thesis);

/// One frame's result; pointers valid until the next push().
struct PipelineFrame {
  std::int64_t frame_index = 0;
  double time_s = 0.0;
  PictureType type = PictureType::kUnknown;
  OdometryStep step{};     ///< the step applied, either method (an intra frame repeats the last)
  PlanarStep planar{};     ///< the planar fit applied (planar method)
  Pose2 pose{};            ///< of the rotation centre in the start frame
  double distance_m = 0.0; ///< accumulated signed forward travel
  double turn_rad = 0.0;   ///< accumulated turn, counter-clockwise positive, not wrapped
  StepPath path = StepPath::kDecoded;
  /// kLongBaseline and kAnchor: how many frames back the key picture measured against lay.
  int key_frames_back = 0;
  RefineStats refine{};    ///< how this field's vectors were normalised
  /// The field analysed: one frame of motion per vector, in the real camera's pixels.
  const MotionField* field = nullptr;
  /// The thesis classifier's records (with OdometryPipelineParams::thesis_debug), else nullptr.
  const StepDebug* debug = nullptr;
};

class MVNAV_API OdometryPipeline {
 public:
  /// `setup` is the camera as mounted (any lens and mount). Throws ConfigError for an
  /// invalid setup or params.
  OdometryPipeline(const CameraSetup& setup, const OdometryPipelineParams& params = {});

  /// The next decoded frame in display order: its vectors and, when at hand, its luma
  /// (nullptr for a motion-vector log). Throws FormatError when the frame size changes,
  /// ConfigError when it differs from the setup's.
  const PipelineFrame& push(const MotionField& raw, const GrayImage* picture);

  [[nodiscard]] const PipelineFrame& last() const noexcept { return frame_; }
  [[nodiscard]] std::int64_t frames() const noexcept { return frames_; }
  /// Frames whose step came from a longer baseline.
  [[nodiscard]] std::int64_t long_steps() const noexcept { return long_steps_; }
  /// I/P frames whose step came from a measurement against the previous I/P picture.
  [[nodiscard]] std::int64_t anchor_steps() const noexcept { return anchor_steps_; }
  /// Vector normalisation summed over the stream.
  [[nodiscard]] const RefineStats& refine_totals() const noexcept { return normaliser_.totals(); }
  [[nodiscard]] std::int64_t refined_fields() const noexcept { return normaliser_.fields(); }
  [[nodiscard]] const CameraSetup& setup() const noexcept { return setup_; }
  [[nodiscard]] const OdometryPipelineParams& params() const noexcept { return params_; }
  /// The ideal camera's lookup table (what the estimators and pictures use).
  [[nodiscard]] const LookupTable& ideal_lut() const noexcept { return ideal_lut_; }

 private:
  [[nodiscard]] bool usable_picture(const MotionField& raw, const GrayImage* picture) const noexcept;
  [[nodiscard]] std::optional<Pose2> last_planar_step() const;
  /// Planar, with pictures: the one-frame fit, replaced by a longer baseline's when slow.
  [[nodiscard]] PlanarStep measure_planar(const MotionField& raw, const GrayImage& picture, int top_px);
  /// A slow frame measured against a picture several frames back (LongBaseline::baseline());
  /// false when not slow or refused.
  [[nodiscard]] bool measure_long(const MotionField& raw, const GrayImage& picture, int top_px, const PlanarStep& one,
                                  PlanarStep& out);
  /// Records an I/P frame; true when B-frames came between it and the last one, or (fast
  /// motion without B-frames) a key picture a few frames back is due.
  bool anchor_due(const MotionField& raw, const PlanarStep& one);
  /// That I/P frame measured against the last I/P picture (or, after B-frames, the last I
  /// picture when near enough); false when refused.
  [[nodiscard]] bool measure_anchor(const MotionField& raw, const GrayImage& picture, int top_px,
                                    const PlanarStep& one, PlanarStep& out);
  /// Frames back to the last I picture before `raw` (0: none seen).
  [[nodiscard]] std::int64_t intra_back(const MotionField& raw) const noexcept;
  void apply_planar(const PlanarStep& step);
  void apply_thesis(const MotionField& field);

  CameraSetup setup_;
  OdometryPipelineParams params_;
  LookupTable ideal_lut_;
  MotionNormaliser normaliser_;
  std::optional<PlanarOdometry> planar_;
  std::optional<VOdometry> thesis_;
  std::optional<LongBaseline> long_baseline_;
  MotionField field_;
  MotionField long_field_;
  StepDebug debug_;
  PipelineFrame frame_;
  std::int64_t frames_ = 0;
  std::int64_t long_steps_ = 0;
  std::int64_t anchor_steps_ = 0;
  std::int64_t last_anchor_ = -1;  // frame index of the last I/P frame
  std::int64_t last_frame_index_ = -1;
  std::int64_t last_anchor_before_ = -1;  // the picture an anchor is measured against
  std::int64_t last_key_ = -1;
  std::int64_t last_intra_ = -1, intra_before_ = -1;  // the last two I frames
  std::deque<std::int64_t> recent_anchors_;  // I/P frames of a stream with B-frames, newest first
  SearchOdds anchor_search_odds_;  // anchors after B-frames
  // Key frames of P-only streams: a search skipped there loses that key's correction, so
  // only after longer runs of misses, probing more often.
  SearchOdds key_search_odds_{8, 4};
  PlanarStep anchor_velocity_{};   // the last anchor span's motion per frame
  double key_motion_px_ = 0.0;     // its image motion, px
  std::int64_t frames_with_pictures_ = 0;
};

}  // namespace mvnav
