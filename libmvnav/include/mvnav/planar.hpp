#pragma once
/// @file planar.hpp  Planar egomotion from encoder motion vectors: a robust 2-D rigid fit
/// (forward, lateral, yaw together, so arcs are one motion) of floor-projected vectors,
/// with a covariance per step. Goes beyond the thesis' one-motion-per-frame model
/// (ALGORITHMS.md §7).
///
/// Model. Each usable vector gives a floor point seen now, q_cur = floor(dst), and where
/// the same floor point was in the previous robot frame, q_prev = floor(dst + motion/scale)
/// (both from LookupTable::floor_point_robot, robot frame, m). The robot's motion from the
/// previous to the current frame is T_prev_cur = (R(yaw), t):  q_prev = R(yaw) q_cur + t.
/// So forward_m = t.x, lateral_m = t.y (the rotation centre's displacement, expressed in the
/// previous robot frame) and yaw_rad = yaw (counter-clockwise positive). This is the same
/// transform as mvnav::Pose2{forward_m, lateral_m, yaw_rad}.
///
/// Estimator: MSAC over 2-point samples (fixed seed, adaptive stop capped at
/// ransac_iterations: deterministic) for the start, then IRLS with a Cauchy loss, each step
/// one Gauss-Newton step on (tx, ty, yaw) with the nonholonomic prior (nonholonomic_sigma_m).
/// Residuals are normalised by each point's floor scale (m per px at the reference pixel),
/// so the fit works in "pixel-equivalent" units where the quarter-pel rounding error is the
/// same everywhere in the frame. The choices and the numbers behind them: planar.cpp and
/// tests/bench/bench_planar_tuning.cpp.
///
/// Pure: no printing, no clocks. PlanarEstimator keeps scratch buffers so that repeated
/// calls do not allocate once the buffers have grown; estimate_planar() gives the same result.
#include "mvnav/export.hpp"
#include "mvnav/geometry.hpp"
#include "mvnav/motion_field.hpp"
#include "mvnav/pose2.hpp"
#include "mvnav/rectify.hpp"
#include "mvnav/vodometry.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

namespace mvnav {

/// Outcome of a planar estimate. Only kOk and kAtSearchLimit carry a motion estimate.
enum class PlanarStatus : std::uint8_t {
  kOk,              ///< estimated
  kNoVectors,       ///< a P/B field without any vector (all intra or skipped): zero step
  kIntraFrame,      ///< an I-frame (or an empty field of unknown type): no motion information
  kTooFewVectors,   ///< fewer than PlanarParams::min_vectors usable vectors: zero step
  kDegenerate,      ///< the usable floor points do not constrain the rotation (e.g. all at one
                    ///< point, or the normal matrix is ill-conditioned): zero step
  kAtSearchLimit,   ///< estimated, but more than at_limit_share of the usable vectors lie within
                    ///< 1 px of the encoder's search range: the step is probably truncated
};

/// "ok", "no vectors", "intra frame", "too few vectors", "degenerate", "at search limit".
[[nodiscard]] MVNAV_API const char* to_string(PlanarStatus status) noexcept;

/// Parameters of estimate_planar(). Use designated initialisers.
struct MVNAV_API PlanarParams {
  /// Evaluated area: vectors whose block centre row v >= eval_top_fraction * H, [0, 1).
  /// Default 0.4: at 320x240 the rows from v = 96 (floor 1.5-2.3 m ahead of the camera foot
  /// is excluded: one quarter-pel there spans > 1 cm of floor).
  double eval_top_fraction = 0.4;
  int min_vectors = 12;              ///< fewer usable vectors -> kTooFewVectors (>= 3)
  /// Encoder search range, px; 0 = unknown (the at-limit check is skipped). (>= 0)
  double search_range_px = 0.0;
  /// Share of usable vectors with max(|mx|, |my|) >= search_range_px - 1 above which the
  /// status is kAtSearchLimit, (0, 1].
  double at_limit_share = 0.2;
  /// Drop vectors whose reference block (w x h around the reference) leaves the frame:
  /// encoders clip them (ALGORITHMS.md §6).
  bool drop_leaving_blocks = true;
  /// ... except those overhanging the frame by at most this much, px (>= 0). As in
  /// VOdometryParams::leaving_tolerance_px: a backward run's bottom row overhangs by <= 2 px.
  double leaving_tolerance_px = 2.0;
  /// Also drop vectors whose reference block the *fitted* motion puts past the frame by more
  /// than leaving_tolerance_px while the vector disagrees with that motion by more than
  /// ransac_threshold_px (checked once, at the MSAC start, before the IRLS). Such a block is
  /// matched against the encoder's edge padding and its vector comes out short, so it passes
  /// the check above on its own (a backward run's bottom row reads 1.9 px short on brick);
  /// see planar.cpp for the numbers that chose it.
  bool drop_leaving_by_model = true;
  /// Weight each vector by 1/scale^2, scale = its floor metres per pixel at the reference
  /// (false: every vector weighs as if scale were 4 mm/px; for comparison only).
  bool scale_weighting = true;
  /// Compare each vector with the motion at its block's texture centroid
  /// (texture_centroid.hpp) when the field has centroids; else at the block centre.
  bool use_texture_centroids = true;
  /// Use each measured point (centre + centroid) as it is instead of rounding it to the
  /// quarter-pel row cache: slower (the LUT's formulas per vector), for rectified fields,
  /// whose points carry the lens mapping (PlanarOdometry sets it for a non-ideal camera).
  bool exact_positions = false;
  /// Most 2-point MSAC samples for the start (>= 0; 0: start from the prior-weighted fit); the
  /// sampling stops earlier once the inlier share seen makes a miss unlikely (0.1 %). 32
  /// samples miss an all-inlier pair with 40 % outliers with probability 0.64^32 = 6e-7.
  int ransac_iterations = 32;
  std::uint32_t ransac_seed = 12345; ///< fixed seed: results are deterministic
  /// MSAC inlier threshold, pixel-equivalent residual (|r| / floor scale), px (> 0).
  double ransac_threshold_px = 1.0;
  int irls_iterations = 6;           ///< maximum IRLS steps (>= 1); see planar.cpp for the choice
  double cauchy_c = 1.5;             ///< Cauchy constant in robust sigmas (> 0; 2.3849 = 95 % Gaussian efficiency)
  /// Floor of the robust residual sigma, pixel-equivalent px (> 0). Quarter-pel rounding alone
  /// gives 0.25/sqrt(12) = 0.072 px per component; the floor keeps an exact field from giving
  /// a zero covariance. 0.05 px is about 1 mm of floor at the bottom rows.
  double min_sigma_px = 0.05;
  double inlier_sigma = 3.0;         ///< a vector is an inlier when |e| < inlier_sigma * sigma (> 0)
  /// Rank test of the 3x3 normal matrix (parameters tx, ty in m and yaw in rad): smallest
  /// over largest eigenvalue below this -> kDegenerate, (0, 1).
  double degenerate_ratio = 1e-9;
  /// Nonholonomic prior: the rotation centre moves along the chord of a constant (v, w) arc,
  /// lateral = forward * tan(yaw / 2), within this sigma per frame, m (>= 0; 0 = off: a free
  /// 3-DOF rigid motion, e.g. for a robot that slips sideways).
  double nonholonomic_sigma_m = 0.0001;
  /// Lever arm that converts yaw into a floor displacement for the dominant-motion class, m (> 0).
  double lever_arm_m = 0.5;
  /// Steps with hypot(forward, lateral) and |yaw| * lever_arm_m both below this are kStop, m (>= 0).
  double stop_threshold_m = 0.001;

  /// Throws ConfigError naming the field when a value is out of range.
  void validate() const;
  friend bool operator==(const PlanarParams&, const PlanarParams&) = default;
};

/// One frame's planar step, T_prev_cur = Pose2{forward_m, lateral_m, yaw_rad}.
struct MVNAV_API PlanarStep {
  PlanarStatus status = PlanarStatus::kNoVectors;
  double forward_m = 0.0;   ///< t.x, m (previous robot frame)
  double lateral_m = 0.0;   ///< t.y, m, positive to the left
  double yaw_rad = 0.0;     ///< rotation, rad, counter-clockwise positive
  /// Covariance of (x, y, yaw) in m^2, m rad, rad^2 - the x,y,yaw block of the row-major 6x6
  /// nav_msgs/Odometry pose covariance (indices 0,1,5). sigma^2 (J^T W J)^-1 of the final
  /// weighted least squares. Zero unless the status carries an estimate.
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  int inliers = 0;          ///< usable vectors with |e| < inlier_sigma * sigma at the solution
  int used = 0;             ///< usable vectors (past reference, in the area, on the floor)
  double sigma_px = 0.0;    ///< robust residual sigma, pixel-equivalent px
  int iterations = 0;       ///< IRLS steps taken
  /// Median |motion| of the used vectors, px; 0 when no vector was used.
  double median_motion_px = 0.0;
  /// The step's size on the image as the fit sees it: RMS over the used vectors of the image
  /// displacement the estimated motion predicts there (pixel-equivalent), px; NaN unless the
  /// status carries an estimate. What ReferenceIntervalController is fed: unlike the raw
  /// median it stays ~0 for a still robot on a noisy, low-contrast floor (where random
  /// quarter-pel vectors give medians of 0.25 px).
  double model_motion_px = std::numeric_limits<double>::quiet_NaN();
  MotionClass dominant = MotionClass::kStop;  ///< which of forward and yaw*lever dominates
};

/// What the planar fit made of one vector of the field (PlanarEstimator::estimate()'s
/// optional output, index-aligned with MotionField::vectors(); for overlays and diagnostics).
enum class PlanarVectorUse : std::uint8_t {
  kUnused,   ///< not used: future reference, above the evaluated area, off the floor, past the
             ///< frame edge, or the field had no estimate (then every vector is kUnused)
  kInlier,   ///< used, |e| < inlier_sigma * sigma at the solution
  kOutlier,  ///< used, with a larger residual (down-weighted by the robust loss)
};

namespace detail {
struct PlanarScratch;
}  // namespace detail

/// Allocation-free (after warm-up) planar estimator. Not thread-safe; one per thread.
class MVNAV_API PlanarEstimator {
 public:
  /// Throws ConfigError for invalid params.
  explicit PlanarEstimator(const PlanarParams& params = {});
  ~PlanarEstimator();
  PlanarEstimator(const PlanarEstimator& other);
  PlanarEstimator& operator=(const PlanarEstimator& other);
  PlanarEstimator(PlanarEstimator&&) noexcept;
  PlanarEstimator& operator=(PlanarEstimator&&) noexcept;
  [[nodiscard]] const PlanarParams& params() const noexcept { return params_; }
  /// Same result as estimate_planar(field, lut, params()). Throws ConfigError when the
  /// field's frame size differs from the LUT's.
  [[nodiscard]] PlanarStep estimate(const MotionField& field, const LookupTable& lut);
  /// The same, and what the fit made of each vector (`uses` resized to field.size()).
  [[nodiscard]] PlanarStep estimate(const MotionField& field, const LookupTable& lut,
                                    std::vector<PlanarVectorUse>& uses);

 private:
  PlanarStep estimate_impl(const MotionField& field, const LookupTable& lut, std::vector<PlanarVectorUse>* uses);
  PlanarParams params_;
  std::unique_ptr<detail::PlanarScratch> s_;  // points, per-row cache, buffers (planar.cpp)
};

/// Accumulates planar steps into distance, turn and the pose of the rotation centre (the
/// planar counterpart of VOdometry). An intra frame repeats the previous step (Chapter VI);
/// kAtSearchLimit keeps its estimate; every other non-kOk status is a zero step (STOP).
/// Not thread-safe.
class MVNAV_API PlanarOdometry {
 public:
  /// Builds the LUT of setup.ideal(); a field of a non-ideal camera (lens, mount) is
  /// rectified before estimation. Throws ConfigError for invalid setup or params.
  explicit PlanarOdometry(const CameraSetup& setup, const PlanarParams& params = {});
  /// Feeds the next frame (display order); returns the step applied. Same as
  /// apply(measure(field)).
  const PlanarStep& update(const MotionField& field);
  /// The frame's step as estimated, nothing accumulated (for a caller that may discard it,
  /// e.g. to re-measure the span over shorter steps). Throws as estimate_planar().
  [[nodiscard]] PlanarStep measure(const MotionField& field);
  /// Accumulates a step from measure() (in display order): an intra frame repeats the
  /// previous step, a step without an estimate is a zero step. Returns the step applied.
  const PlanarStep& apply(PlanarStep step);
  /// Makes `step` the one an intra frame repeats and last_step() reports, pose untouched:
  /// after a step that also corrected earlier ones, the motion per frame to carry on.
  void carry(const PlanarStep& step) noexcept { last_ = step; }

  [[nodiscard]] const PlanarStep& last_step() const noexcept { return last_; }
  /// Accumulated signed forward travel, m.
  [[nodiscard]] double distance_m() const noexcept { return distance_m_; }
  /// Accumulated turn (counter-clockwise positive, not wrapped), rad.
  [[nodiscard]] double turn_rad() const noexcept { return turn_rad_; }
  /// Pose of the rotation centre in the start frame.
  [[nodiscard]] const Pose2& pose() const noexcept { return pose_; }
  [[nodiscard]] std::int64_t frames() const noexcept { return frames_; }
  /// The ideal camera's table (fields are rectified into it first, rectify.hpp).
  [[nodiscard]] const LookupTable& lut() const noexcept { return lut_; }

 private:
  FieldRectifier rectifier_;
  LookupTable lut_;
  PlanarEstimator estimator_;
  PlanarStep last_{};
  Pose2 pose_{};
  double distance_m_ = 0.0;
  double turn_rad_ = 0.0;
  std::int64_t frames_ = 0;
};

/// Robust planar step of one frame (see the file comment). Pure. Throws ConfigError for
/// invalid params or a field whose frame size differs from the LUT's.
/// One frame's share of a step that spans `frames` frames of constant (v, w): the k-th root
/// of the step on SE(2) (its twist divided by k), so an arc stays on its circle; covariance
/// divided by k^2. For fields whose vectors reference a picture several frames back when no
/// picture is at hand to measure one frame (a motion-vector log with B-frames). frames >= 1.
[[nodiscard]] MVNAV_API PlanarStep step_fraction(const PlanarStep& step, int frames);

[[nodiscard]] MVNAV_API PlanarStep estimate_planar(const MotionField& field, const LookupTable& lut,
                                         const PlanarParams& params = {});

/// The planar step as the common OdometryStep (rigid = true): forward, lateral and yaw as
/// estimated, motion = the dominant class, valid_blocks = inliers. Status: kOk and
/// kAtSearchLimit -> kOk; kIntraFrame -> kIntraFrame; kNoVectors -> kNoVectors; kTooFewVectors
/// and kDegenerate -> kTooFewValid (motion STOP, zero step, as estimate_step() gives).
[[nodiscard]] MVNAV_API OdometryStep to_odometry_step(const PlanarStep& step) noexcept;

}  // namespace mvnav
