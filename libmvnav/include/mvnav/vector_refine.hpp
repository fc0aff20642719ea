#pragma once
/// @file vector_refine.hpp  Every vector as one displayed frame of motion, whatever encoded it.
///
/// A decoder's vectors point into whichever picture the encoder chose: the previous one, the
/// anchor three frames back for a P-frame after two B-frames, any of several references in
/// H.264, or a future picture for a B-frame. FFmpeg's `source` only says past or future, and
/// some encoders' B-frame vectors (MPEG-4 direct mode) are not the block's motion at all.
/// The estimators read each vector as the motion from the previous displayed frame, so a
/// field is first turned into exactly that:
/// - with the decoded pictures (refine_field()), every block's motion from the previous
///   picture is measured there, by Lucas-Kanade steps to sub-pixel accuracy, starting from the
///   better (lower SAD) of two seeds: the decoded vector divided by the distance to the picture
///   it references (the recent picture its block matches best at the vector's position), and
///   the block's motion in the previous frame (constant velocity). Blocks without a vector
///   (intra, B blocks predicted from the future only, I-frames) are measured from the second
///   seed alone, so every displayed frame gets its own motion;
/// - without pictures (a motion-vector log: ReferenceTracker), each past vector's motion is
///   divided by the distance to the last I or P frame before it, in display order.
/// Future vectors are not used: their reference is displayed later, so reading them would
/// delay every frame by the reordering depth.
#include "mvnav/camera.hpp"
#include "mvnav/export.hpp"
#include "mvnav/image.hpp"
#include "mvnav/motion_field.hpp"
#include "mvnav/pose2.hpp"

#include <array>
#include <cstdint>
#include <deque>
#include <optional>
#include <span>
#include <utility>
#include <vector>

namespace mvnav {

/// A picture displayed before the current one.
struct PastPicture {
  std::int64_t frame_index = 0;  ///< display-order index
  ImageView luma;                ///< plane 0: the decoded luma
};

struct MVNAV_API RefineParams {
  /// Lucas-Kanade (Gauss-Newton) steps per vector at most; 0 = identify the reference only.
  int iterations = 2;
  /// At most this many steps (or `iterations`, if more) for the measurements against a key
  /// picture (MotionNormaliser::measure_back: long baselines, anchors), which carry the pose
  /// from one key to the next: from a seed off by a share of the motion, two steps leave part
  /// of that error in low-rate pictures (docs/decisions.md), and it adds up over the keys.
  int key_iterations = 4;
  /// A block's steps end once one moves it less than this, px (0 = always all steps).
  double converged_px = 0.05;
  /// A macroblock's partitions (H.264's 16x8, 8x16, 8x8; MPEG-4's 4MV) that tile it and moved
  /// within 1 px of each other are measured as one 16x16 block: cheaper, as accurate for the
  /// odometry. Off for mount calibration, whose fit uses where in the block each one lies.
  bool merge_partitions = true;
  /// A refinement moving the vector further than this is refused (the block is ambiguous
  /// or occluded): the decoded vector is kept, px.
  double max_correction_px = 1.5;
  /// Minimum mean squared gradient over the block, grey levels^2 per px^2, for a refinement:
  /// flatter blocks keep the decoded vector.
  double min_texture = 4.0;
  /// A measurement is accepted where the reference explains the block: mean squared residual
  /// at most this share of the block's grey-level variance (plus coding noise). A
  /// match in perspective on fine texture leaves ~0.3-0.5, an unrelated block ~2.
  double max_residual_share = 0.7;
  /// The structural guess is kept when the block matches there within this mean absolute
  /// difference, grey levels per px; otherwise the other recent pictures are tried.
  double match_sad_per_px = 6.0;
  /// In the pass seeded by the whole-picture search (search_radius_px), where neither seed
  /// leads Lucas-Kanade to a match: a SAD search this far around the better one (2 px steps,
  /// then 1 px), px; 0 = none.
  int rescue_radius_px = 16;
  /// Where most textured blocks stay unmeasured, a search of the whole picture at quarter
  /// resolution this far (px; vertically 3/4 of it) seeds a second pass; 0 = none. In the
  /// bench: rotations of 3 deg per frame (34 px) starting in intra frames.
  int search_radius_px = 64;
  /// Decoded vectors that could not be measured are used only while fewer blocks than this
  /// were measured; with that many the field stands on measurements alone. Also the least
  /// an intra frame needs measured (and an eighth of its floor area) to count as motion.
  int unmeasured_kept_below = 16;
  /// A field (other than intra) where less than this share of the textured blocks could be
  /// measured counts as intra: no motion measured, the estimators carry the last step on.
  double min_measured_share = 0.25;
  /// 1 = every block; k > 1 = the blocks with (column + row) % k == 0 only (the others are
  /// left out of the field, vectors and all): a cheaper field where another measurement
  /// carries the step (LongBaseline's slow frames), 1..4.
  int block_stride = 1;
  /// Another picture must match this much better (SAD ratio) than the best so far to be
  /// chosen: ties (a still robot, flat blocks) keep the guess.
  double switch_ratio = 0.8;
  /// Throws ConfigError naming the field.
  void validate() const;
};

/// How a field's vectors were normalised.
struct MVNAV_API RefineStats {
  static constexpr int kMaxDistance = 16;
  int vectors_in = 0;       ///< vectors of the raw field
  int used = 0;             ///< past vectors in the output field
  int refined = 0;          ///< of which refined by Lucas-Kanade on the previous picture
  int predicted = 0;        ///< of which seeded by the previous frame's motion
  int rescued = 0;          ///< of which found by a SAD search where neither seed held
  int textured = 0;         ///< blocks with texture enough to be measured on the pictures
  int unmeasured_dropped = 0;  ///< decoded vectors left out: unmeasured in a field measured enough
  int searched = 0;         ///< fields measured again from a coarse search of the whole picture
  int search_tried = 0;     ///< fields where that search was made (searched: where it measured more)
  int future_dropped = 0;   ///< future vectors left out
  int no_reference = 0;     ///< past vectors whose reference picture was not available (dropped)
  /// How many used vectors referenced the picture d frames back (index d, 1..kMaxDistance).
  std::array<int, kMaxDistance + 1> by_distance{};
  /// The most common reference distance of the field's used vectors (0 without any).
  [[nodiscard]] int typical_distance() const noexcept;
};

/// Display-order bookkeeping of I and P pictures, for inputs without pictures.
class MVNAV_API ReferenceTracker {
 public:
  /// Frames back to the picture this field's past vectors reference: the last I or P frame
  /// shown before it (1 when none has been seen yet, as for a stream starting on a P-frame).
  [[nodiscard]] int past_distance(const MotionField& field) const noexcept;
  /// Records `field` (call once per field, in display order, after past_distance()).
  void observe(const MotionField& field) noexcept;

 private:
  std::int64_t last_anchor_ = -1;
};

/// `out` = `raw`'s past vectors with their motion divided by `distance_frames` (exactly: the
/// motion_scale is multiplied), future vectors dropped; metadata and texture centroids kept
/// in step with the vectors. Returns what was done. Throws ConfigError when distance < 1.
MVNAV_API RefineStats normalise_field(const MotionField& raw, int distance_frames, MotionField& out);

/// `out` = `raw` as one frame of motion per block, measured on the pictures (see above):
/// `current` is the picture `raw` belongs to, `past` the pictures displayed before it, most
/// recent first (absent ones are simply not candidates). `guess_distance` is the structural
/// guess (ReferenceTracker); `previous_flow` the previous frame's output (nullptr: none).
/// Vectors whose block centre lies above row `top_v_px` are normalised with the guess but not
/// measured (outside an estimator's area). Measured motion is stored in 1/4096 px. Pure;
/// throws ConfigError when a picture's size differs from the field's.
MVNAV_API RefineStats refine_field(const MotionField& raw, const ImageView& current, std::span<const PastPicture> past,
                         int guess_distance, const RefineParams& params, MotionField& out, int top_v_px = 0,
                         const MotionField* previous_flow = nullptr);

/// The flow a robot step predicts at every macroblock centre of a w x h frame (cells without a
/// floor point or whose point leaves the view are left out): motion = where the block's floor
/// point was in the previous frame, px, at motion_scale 4096. `step` is the previous robot
/// frame seen from the current one (PlanarStep's forward, lateral, yaw).
MVNAV_API void predicted_flow(const CameraModel& camera, const Pose2& step, std::int64_t frame_index, MotionField& out);

/// Whole-picture searches (RefineParams::search_radius_px) of one kind of field that keep
/// measuring no more than the seeds did (pictures that match nowhere, as low-rate B-frames,
/// where each search costs ten fields' work) are made less often: after `misses` in a row, in
/// every `probe`-th field of that kind, until one helps again.
class SearchOdds {
 public:
  SearchOdds(int misses = 4, int probe = 8) noexcept : max_misses_(misses), probe_(probe < 1 ? 1 : probe) {}
  /// Whether this field of the kind gets the search (counts the fields asked about).
  [[nodiscard]] bool worth() noexcept { return misses_ < max_misses_ || ++skipped_ % probe_ == 0; }
  /// The field's outcome: a search made that measured more, or not.
  void record(const RefineStats& st) noexcept {
    if (st.search_tried > 0) misses_ = st.searched > 0 ? 0 : misses_ + 1;
  }

 private:
  int max_misses_, probe_;
  int misses_ = 0, skipped_ = 0;
};

/// The stateful wrapper a stream needs: the reference tracker and the recent pictures.
/// Feed every field in display order; a field without a picture (a log) is normalised from
/// the picture types alone.
class MVNAV_API MotionNormaliser {
 public:
  /// `history_frames`: pictures kept as candidate references (1..RefineStats::kMaxDistance).
  explicit MotionNormaliser(const RefineParams& params = {}, int history_frames = 16);
  /// `out` = `raw` as one frame of motion per vector (see refine_field()). `picture`: the
  /// field's decoded luma, or nullptr. `last_step`: the robot's last measured step, with the
  /// camera set_camera() gave: the second seed is then the flow it predicts (dense, whatever
  /// the previous field held) instead of the previous field's vectors. Returns this field's
  /// statistics.
  /// `block_stride` overrides RefineParams::block_stride for this field.
  const RefineStats& process(const MotionField& raw, const GrayImage* picture, MotionField& out, int top_v_px = 0,
                             const Pose2* last_step = nullptr, int block_stride = 1);
  /// The picture process() took last, measured against the kept (or held) picture
  /// `frames_back` frames before it: every block from the flow `predicted` (that frame seen from the current one,
  /// as a PlanarStep's pose) foretells, no vectors; the motion spans all those frames
  /// (LongBaseline). False, `out` untouched, when that picture is not kept or no camera is set;
  /// false with `out` empty when nothing could be measured. `whole_picture_search`: where the
  /// prediction leads most blocks nowhere, search the whole picture (RefineParams::search_radius_px).
  bool measure_back(int frames_back, const Pose2& predicted, MotionField& out, int top_v_px = 0,
                    bool whole_picture_search = true);
  /// Keeps the picture process() took last beyond the history, as a key for measure_back()
  /// (one at a time: it replaces the last). False when there is none.
  bool hold_key();
  /// The camera for last_step's predictions (its frame size must be the fields').
  void set_camera(const CameraSetup& setup);
  /// Sums over every field processed.
  [[nodiscard]] const RefineStats& totals() const noexcept { return totals_; }
  /// The last measure_back()'s statistics (all zero when it returned before measuring).
  [[nodiscard]] const RefineStats& last_back() const noexcept { return back_; }
  [[nodiscard]] std::int64_t fields() const noexcept { return fields_; }

 private:
  RefineParams params_;
  int history_ = 16;
  ReferenceTracker tracker_;
  std::deque<std::pair<std::int64_t, GrayImage>> ring_;  // most recent first
  std::vector<PastPicture> past_;
  GrayImage held_;  // hold_key()'s picture, the frame held_index_ (-1: none)
  std::int64_t held_index_ = -1;
  MotionField previous_;  // the last output field (one frame of motion per block)
  MotionField predicted_;
  std::optional<CameraModel> camera_;
  std::vector<Eigen::Vector2d> cell_floor_m_;  // its macroblock centres' floor points (predicted_flow)
  std::vector<std::uint8_t> cell_sees_floor_;
  bool have_previous_ = false;
  SearchOdds b_search_odds_;  // B-frames' fields
  RefineStats last_;
  RefineStats back_;  // measure_back()'s
  RefineStats totals_;
  std::array<double, RefineStats::kMaxDistance + 1> recent_{};  // decaying counts per reference distance
  std::int64_t fields_ = 0;
};

}  // namespace mvnav
