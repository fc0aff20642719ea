#pragma once
/// @file vodometry.hpp  Visual odometry from encoder motion vectors: the thesis method
/// (Chapter V, Fig 5.1-5.7; Chapter VI, Fig 6.2/6.4), as pure functions plus a thin
/// accumulator.
///
/// Per frame (estimate_step()):
///  1. classify_motion()   - every usable vector votes FORWARD, BACKWARD, LEFT or RIGHT
///                           through the 2V_f x 2V_f virtual square (Fig 5.2); majority wins.
///  2. reject_outliers()   - gate the winner's voters around their mean hit point (Fig 5.3-5.5).
///  3. estimate_translation() or estimate_rotation() - per kept vector, filtered per MB row
///                           and then over rows (mean or median).
/// VOdometry integrates the steps into distance, turn and a planar pose.
///
/// Conventions: SI units; robot frame x forward, y left, yaw counter-clockwise positive
/// (a LEFT turn is positive); pixels and vectors as in motion_field.hpp. Internally the
/// classifier uses the thesis' image plane: x = u - W/2 (right), y = H/2 - v (up), and an
/// MPEG vector (centre -> reference) m = (motion_x, -motion_y) / motion_scale.
///
/// The core never prints, opens files or reads clocks; every function here is pure except
/// the documented in-place ones and the VOdometry/VOdometryEstimator members.
#include "mvnav/camera.hpp"
#include "mvnav/export.hpp"
#include "mvnav/geometry.hpp"
#include "mvnav/motion_field.hpp"
#include "mvnav/pose2.hpp"
#include "mvnav/rectify.hpp"

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <utility>
#include <vector>

namespace mvnav {

/// The one motion a frame is classified as (the thesis assumes one motion per frame).
enum class MotionClass : std::uint8_t { kStop, kForward, kBackward, kLeft, kRight };

/// "STOP", "FORWARD", "BACKWARD", "LEFT", "RIGHT".
[[nodiscard]] MVNAV_API const char* to_string(MotionClass motion) noexcept;

/// Outcome of one frame's estimate. Every status except kOk comes with motion STOP and a
/// zero step from estimate_step(); VOdometry replaces a kIntraFrame step by the previous motion.
enum class StepStatus : std::uint8_t {
  kOk,           ///< classified FORWARD/BACKWARD/LEFT/RIGHT and estimated
  kNoVectors,    ///< the field holds no vectors at all (e.g. a P-frame of intra blocks): STOP
  kTooFewValid,  ///< fewer than min_valid_blocks votes for the winner, or kept after outlier
                 ///< rejection: STOP. This is also the normal outcome for a standing robot
                 ///< (zero vectors do not vote).
  kIntraFrame,   ///< an I-frame (or an empty field of unknown type): no motion information;
                 ///< VOdometry repeats the previous frame's motion (Chapter VI)
};

/// "ok", "no vectors", "too few valid", "intra frame".
[[nodiscard]] MVNAV_API const char* to_string(StepStatus status) noexcept;

/// Per-vector and per-row filter (thesis: "either mean or median").
enum class RobustFilter : std::uint8_t { kMean, kMedian };

/// How the mean filter combines the per-row results.
enum class RowWeighting : std::uint8_t {
  kEqual,         ///< every MB row counts the same (the thesis)
  kDisplacement,  ///< each row weighted by its mean vector length in px (see VOdometryParams)
};

/// Parameters of the visual odometry (Fig 6.4). Defaults are neutral (biases 1.0); the
/// thesis' calibrated settings were fw_bias 0.97, bw_bias 1.00, turn_bias 0.75 (the last one
/// compensated its uncorrected rotation model, see estimate_rotation()).
/// Use designated initialisers: `VOdometryParams{.filter = RobustFilter::kMedian}`.
struct MVNAV_API VOdometryParams {
  double fw_bias = 1.0;             ///< FORWARD distance calibration factor (> 0)
  double bw_bias = 1.0;             ///< BACKWARD distance calibration factor (> 0)
  double turn_bias = 1.0;           ///< LEFT/RIGHT angle calibration factor (> 0)
  double threshold_px = 50.0;       ///< outlier gate half-width around the mean hit point, px (> 0)
  int min_valid_blocks = 35;        ///< fewer winner votes / kept vectors than this -> STOP (>= 1)
  /// Evaluated area: vectors whose block centre row v satisfies v >= eval_top_fraction * H
  /// (default: the lower half of the image, [0, 1)). At 320x240 the default keeps the 8 MB
  /// rows centred at v = 120..232, the thesis' "active portion" (also the precipice bands).
  double eval_top_fraction = 0.5;
  RobustFilter filter = RobustFilter::kMean;  ///< filter per MB row and over the rows
  /// Beyond the thesis: with the mean filter, weight each row's result by its mean vector
  /// length in px (the y component for translation, x for rotation). Vectors are rounded to the codec's sub-pel step, so a row whose vectors
  /// are short carries a larger relative error; at constant speed every frame rounds the
  /// same way, so the error does not average out over a run. Weighting by length makes the
  /// estimate (sum of rounding errors) / (sum of lengths) instead of the mean of per-row
  /// relative errors. Ignored by the median filter.
  RowWeighting row_weighting = RowWeighting::kEqual;
  /// Drop vectors whose reference block (w x h around the reference position) extends past
  /// the frame: encoders clip such vectors, which shortens turns (ALGORITHMS.md §6).
  /// False gives the thesis' behaviour (every vector in the area is used).
  bool drop_leaving_blocks = true;
  /// With drop_leaving_blocks: a reference block may overhang the frame by up to this many
  /// px and still count (>= 0). The encoder matches an overhanging block against its edge
  /// padding, which pulls the vector short in proportion to the overhang; a small overhang
  /// costs little, while dropping the whole bottom row (slow backward driving, vectors of
  /// ~2 px) loses one of the eight rows that average the sub-pel rounding (docs/decisions.md).
  /// 0 drops every overhanging block.
  double leaving_tolerance_px = 2.0;
  /// Beyond the thesis: after the heading gate, a kept vector whose own estimate (step or
  /// yaw) lies more than value_gate_sigma robust standard deviations from the frame's
  /// median is dropped before filtering. The robust sigma is 1.4826 * MAD, at least 5 % of
  /// |median| and at least 2 mm / 0.1 deg (quarter-pel rounding alone spreads the values). The heading gate looks only at
  /// directions, so a block matched one texture period off (a brick length on a brick floor)
  /// passed it and moved the mean.
  /// 0 disables (the thesis' behaviour).
  double value_gate_sigma = 3.0;

  /// Throws ConfigError naming the field when a value is out of range.
  void validate() const;
  /// validate(), plus the checks that need the frame: the evaluated area must start below
  /// the horizon and hold at least min_valid_blocks macroblocks (else no frame could ever be
  /// classified). Throws ConfigError naming the field.
  void validate_for(const CameraGeometry& geometry) const;

  friend bool operator==(const VOdometryParams&, const VOdometryParams&) = default;
};

/// How the classifier used one vector.
enum class VectorUse : std::uint8_t {
  kOutsideArea,  ///< block centre above the evaluated area
  kFutureRef,    ///< future reference (B-frame, source > 0): never mixed with past references
  kLeavesFrame,  ///< reference block leaves the frame (drop_leaving_blocks)
  kZero,         ///< zero vector: does not vote
  kVoted,        ///< voted (see VectorVote::vote and kept)
};

/// One vector's record, in the field's order.
struct MVNAV_API VectorVote {
  VectorUse use = VectorUse::kOutsideArea;
  MotionClass vote = MotionClass::kStop;  ///< kStop unless use == kVoted
  bool kept = false;    ///< voted for the winner and passed reject_outliers()
  /// Gate coordinate, px: FORWARD/BACKWARD the hit x on the top side (flipped ray for
  /// BACKWARD); LEFT/RIGHT the hit y on the side after moving the base to the x axis.
  double gate_px = 0.0;
  /// The vector's own estimate once estimated: forward_m (FORWARD/BACKWARD) or yaw_rad
  /// (LEFT/RIGHT), before the bias; NaN when not computed.
  double value = std::numeric_limits<double>::quiet_NaN();
};

/// Result of classify_motion(); reject_outliers() updates it in place.
struct Classification {
  MotionClass motion = MotionClass::kStop;  ///< majority vote, STOP below min_valid_blocks
  MotionClass winner = MotionClass::kStop;  ///< majority class before the STOP rule (STOP: no votes)
  std::array<int, 5> votes{};  ///< votes per MotionClass (index = enum value; kStop stays 0)
  int winner_votes = 0;        ///< votes of the majority class
  int kept = 0;                ///< kept voters after reject_outliers() (0 before)
  double gate_center_px = 0.0; ///< mean gate coordinate of the winner's voters ("heading")
  std::vector<VectorVote> vectors;  ///< one record per field vector, same order

  [[nodiscard]] int votes_for(MotionClass m) const noexcept { return votes[static_cast<std::size_t>(m)]; }
};

/// Classifies the frame's motion by the virtual square (Fig 5.2; Eq 4.11 for V_f).
///
/// The square is [-V_f, V_f]^2 in the image plane (centre origin, y up), V_f = v_y px, so
/// its top side passes through the vanishing point. Each usable vector is a ray from its
/// block centre along the MPEG vector. A ray "hits" the side through which it leaves the
/// square (a block centre already beyond a side, possible for wide lenses, hits that side at
/// once when the ray points outward). Votes:
///  - pointing up (m_y > 0) and hitting the top side: FORWARD;
///  - pointing down (m_y < 0) and the flipped ray hitting the top side: BACKWARD;
///  - otherwise by the side the unflipped ray hits: LEFT (m_x < 0: a left turn moves the
///    scene right, so the vector points left) or RIGHT (m_x > 0); a down-pointing ray that
///    leaves through the bottom side votes by the sign of m_x likewise.
/// Ties at a corner go to the top side. Zero vectors, future references, vectors outside
/// the evaluated area and (with drop_leaving_blocks) vectors whose reference block leaves
/// the frame do not vote. The winner is the class with the most votes (ties: FORWARD,
/// BACKWARD, LEFT, RIGHT order); below min_valid_blocks votes the frame is STOP.
/// Each voter's gate coordinate for reject_outliers() is computed here.
/// Preconditions: params.validate() passed; the field's frame size equals the geometry's.
[[nodiscard]] MVNAV_API Classification classify_motion(const MotionField& field, const CameraGeometry& geometry,
                                             const VOdometryParams& params);
/// As above, reusing `out`'s storage (no allocation once its capacity suffices).
MVNAV_API void classify_motion(const MotionField& field, const CameraGeometry& geometry, const VOdometryParams& params,
                     Classification& out);

/// Outlier rejection (Fig 5.3-5.5), in place: marks as kept the winner's voters whose gate
/// coordinate lies within +-threshold_px of the voters' mean (the thesis' frame "heading",
/// used only as a gate). FORWARD/BACKWARD gate on the hit x on the top side (the flipped
/// ray for BACKWARD); LEFT/RIGHT first move each vector vertically so its base lies on the
/// image x axis (y = 0), then gate on the hit y on the left/right side.
/// @return the number kept (also stored in classification.kept); 0 for STOP.
MVNAV_API int reject_outliers(Classification& classification, const VOdometryParams& params) noexcept;

/// Translation (Eq 5.1, "Calculation of Robot Translation"): per kept vector
/// Y(v_ref) - Y(v_cur) from the row LUT (v_cur the block centre row, v_ref = v_cur +
/// motion_y/motion_scale, sub-pel exact), forward positive; filtered per MB row, then the
/// same filter over the row results; times fw_bias (FORWARD) or bw_bias (BACKWARD).
/// Vectors whose reference row sees no floor are skipped. Stores each vector's value in
/// classification.vectors[i].value.
/// @return forward step, m; nullopt unless the classification is FORWARD/BACKWARD with at
///         least one usable kept vector.
/// Preconditions: reject_outliers() ran; the lut matches the field's frame size.
[[nodiscard]] MVNAV_API std::optional<double> estimate_translation(const MotionField& field, Classification& classification,
                                                         const LookupTable& lut, const VOdometryParams& params);

/// Rotation ("Calculation of Robot Rotation", Eq 5.2-5.5, made exact and dimensionally sound).
///
/// Model. For a pure rotation psi about the rotation centre (the robot origin), a floor point
/// at p_cur in the current robot frame was at p_prev = R(psi) p_cur in the previous one. The
/// block centre sees p_cur; the reference position (centre + motion/motion_scale) sees p_prev.
/// Both are back-projected to the floor through the LUTs (row -> forward distance Y(v),
/// row -> lateral m/px), in the robot frame (camera foot point at offset_m = z_c), and
///     psi_i = atan2(p_cur x p_prev, p_cur . p_prev),
/// the angle swept about the rotation centre. Counter-clockwise (LEFT) is positive. The
/// camera's sideways travel (the thesis' x_c) is thereby removed exactly.
///
/// Relation to the thesis. A point at horizontal distance D from the camera and bearing phi
/// moves, for a small psi, by psi (-p_y, p_x); across the line of sight that is
/// psi (D + z_c cos phi), so the bearing change the camera sees is
///     dphi = psi (D + z_c cos phi) / D,   i.e.  psi = dphi * D / (D + z_c cos phi).
/// Eq 5.2 writes the same correction as atan((x0 - x1)/(F + z_c)), adding a focal length in
/// px to z_c in cm; the sound form divides by (1 + z_c cos phi / D) with D and z_c both in
/// metres. For the thesis rig D = 0.55..1.3 m, a factor 0.62..0.79: the "~40 %" inflation.
///
/// Why the exact form: the linear and first-order forms leave a bias that the thesis' turn_bias
/// absorbed (a column's floor bearing grows toward the bottom rows; a pure turn also moves
/// points vertically); back-projecting both positions leaves none, at the same noise, so no
/// turn_bias is needed with a correct camera model (the comparison: docs/decisions.md).
///
/// Per-vector values are filtered per MB row and then over rows, times turn_bias; stored in
/// classification.vectors[i].value.
/// @return yaw step, rad; nullopt unless LEFT/RIGHT with at least one usable kept vector.
/// Preconditions: reject_outliers() ran; the lut matches the field's frame size.
[[nodiscard]] MVNAV_API std::optional<double> estimate_rotation(const MotionField& field, Classification& classification,
                                                      const LookupTable& lut, const VOdometryParams& params);

namespace detail {
/// Reusable buffers of one estimate (implementation detail of VOdometryEstimator).
struct StepScratch {
  struct RowValue {
    int row;        ///< MB row of the vector
    double value;   ///< the vector's own estimate (step m or yaw rad)
    double px;      ///< |motion| along the estimate's axis, px (y: translation, x: rotation)
  };
  std::vector<RowValue> row_values;  ///< per-vector values of the kept vectors
  std::vector<double> group;         ///< one row's values
  std::vector<double> rows;          ///< per-row results
  std::vector<double> row_px;        ///< per-row mean vector length, px
};
}  // namespace detail

/// One frame's estimate: the step type both odometry methods give the precipice detector
/// and the pipeline (the thesis method fills one motion, the planar one all of them; see
/// to_odometry_step() in planar.hpp).
struct OdometryStep {
  StepStatus status = StepStatus::kNoVectors;
  MotionClass motion = MotionClass::kStop;
  int valid_blocks = 0;    ///< kept voters (after outlier rejection); planar: inliers
  double forward_m = 0.0;  ///< signed translation of the rotation centre, forward positive, m
  double yaw_rad = 0.0;    ///< signed rotation, counter-clockwise (LEFT) positive, rad
  /// Sideways translation of the rotation centre, left positive, m (0 from the thesis method).
  double lateral_m = 0.0;
  /// True when (forward_m, lateral_m, yaw_rad) is one rigid floor motion measured together
  /// (the planar method: an arc is forward and yaw at once). False for the thesis method,
  /// whose step is one motion class with the others zero.
  bool rigid = false;

  friend bool operator==(const OdometryStep&, const OdometryStep&) = default;
};

/// Optional diagnostics of estimate_step() (for overlays and tests).
struct StepDebug {
  Classification classification;  ///< votes, per-vector records (use, vote, kept, gate, value)
};

/// Estimates one frame's motion (Fig 5.1): classify, reject outliers, estimate.
/// Pure; never throws for data-dependent outcomes, check `status`:
///  - picture type I: kIntraFrame; empty field: kIntraFrame if its type is unknown (no side
///    data at all is what an I-frame gives), else kNoVectors;
///  - winner votes or kept voters below min_valid_blocks, or nothing estimable: kTooFewValid.
/// This wrapper allocates its scratch per call; VOdometryEstimator does not.
/// @param field  vectors of the newer frame (motion_field.hpp); only past references are used
/// @param lut    tables of the camera that produced the field
/// @param debug  if not null, receives the classification and per-vector records
/// Preconditions: params.validate_for(lut.geometry()) passed.
/// Throws ConfigError when a non-empty field's frame size differs from the lut's.
[[nodiscard]] MVNAV_API OdometryStep estimate_step(const MotionField& field, const LookupTable& lut,
                                         const VOdometryParams& params = {}, StepDebug* debug = nullptr);

/// estimate_step() with its buffers kept between calls: no allocation per frame in steady
/// state. Not thread-safe (one per stream); const members are.
class MVNAV_API VOdometryEstimator {
 public:
  /// Validates setup and params (ConfigError naming the field).
  explicit VOdometryEstimator(const CameraSetup& setup, const VOdometryParams& params = {});

  /// Same contract and results as estimate_step(field, lut(), params(), debug), on the field
  /// rectified into setup.ideal() when the camera is not ideal (rectify.hpp).
  [[nodiscard]] OdometryStep estimate(const MotionField& field, StepDebug* debug = nullptr);

  /// The ideal camera's table.
  [[nodiscard]] const LookupTable& lut() const noexcept { return lut_; }
  [[nodiscard]] const VOdometryParams& params() const noexcept { return params_; }
  /// The last frame's classification (valid until the next estimate()).
  [[nodiscard]] const Classification& last_classification() const noexcept { return classification_; }

 private:
  FieldRectifier rectifier_;
  LookupTable lut_;
  VOdometryParams params_;
  Classification classification_;
  detail::StepScratch scratch_;
};

/// Accumulates per-frame steps into distance, turn and the pose of the rotation centre
/// (Fig 6.2: intermediate and accumulated distance and angle).
///
/// Each step is integrated as a translation along the current heading followed by a
/// rotation about the centre (one motion per frame, so the order is immaterial). An
/// intra frame (kIntraFrame) repeats the previous frame's motion (Chapter VI); every other
/// non-kOk step is STOP, a zero step. Not thread-safe.
class MVNAV_API VOdometry {
 public:
  /// Validates setup and params (ConfigError naming the field).
  explicit VOdometry(const CameraSetup& setup, const VOdometryParams& params = {});

  /// Feeds the next frame (display order) and returns the step applied.
  const OdometryStep& update(const MotionField& field, StepDebug* debug = nullptr);
  /// Applies an externally computed step (same rules as update()).
  const OdometryStep& apply(const OdometryStep& step) noexcept;
  /// Back to the start: zero pose, distance, turn, and a STOP previous motion.
  void reset() noexcept;

  /// The last step applied (intermediate distance/angle); for an intra frame the repeated one.
  [[nodiscard]] const OdometryStep& last_step() const noexcept { return last_; }
  /// Accumulated signed distance (forward positive), m.
  [[nodiscard]] double distance_m() const noexcept { return distance_m_; }
  /// Accumulated signed turn (counter-clockwise positive, not wrapped), rad.
  [[nodiscard]] double turn_rad() const noexcept { return turn_rad_; }
  /// Pose of the rotation centre in the start frame (yaw wrapped to (-pi, pi]).
  [[nodiscard]] const Pose2& pose() const noexcept { return pose_; }
  /// Frames fed since construction or reset().
  [[nodiscard]] std::int64_t frames() const noexcept { return frames_; }
  [[nodiscard]] const VOdometryEstimator& estimator() const noexcept { return estimator_; }

 private:
  VOdometryEstimator estimator_;
  OdometryStep last_{StepStatus::kTooFewValid, MotionClass::kStop, 0, 0.0, 0.0};
  Pose2 pose_{};
  double distance_m_ = 0.0;
  double turn_rad_ = 0.0;
  std::int64_t frames_ = 0;
};

/// Calibration factor for a bias parameter: truth / measured (e.g. a 1 m run measured as
/// 1.03 m gives 0.971 for fw_bias). Throws ConfigError when either value is not finite,
/// measured is (near) zero, or the signs differ.
[[nodiscard]] MVNAV_API double calibrate_bias(double measured, double truth);

}  // namespace mvnav
