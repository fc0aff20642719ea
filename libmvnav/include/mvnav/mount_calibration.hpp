#pragma once
/// @file mount_calibration.hpp  Self-calibration of the camera mount from two drives over a
/// flat floor: a straight drive of known length gives the height, pitch, roll and mount yaw;
/// a turn in place (any angle) gives the rotation centre, i.e. the camera's forward and
/// lateral offset. Goes beyond the thesis, which measured the rig by hand (ALGORITHMS.md §7).
///
/// Straight drive. The image motion of a plane under a pure translation parallel to it is an
/// elation: its vanishing line is the floor's horizon (pitch and roll), its vertex the
/// direction of travel (mount yaw), its size the step over the height. So, at unit height,
/// every vector's measured point is put on the floor with a trial camera, moved by the
/// frame's forward step s_k, projected back, and compared with where the vector says the
/// point was: a reprojection residual in px. Levenberg-Marquardt over (pitch, roll, yaw) and
/// every s_k (the frame parameters are eliminated by a Schur complement, numeric
/// derivatives), iteratively reweighted with a Cauchy loss on each frame's robust residual
/// sigma against bad matches. Then height = distance / |sum of s_k|.
/// A slightly curved drive biases the yaw by curvature x the lever arm from the rotation
/// centre to the seen floor (about 1.3 m on the thesis rig: 0.1 deg of heading change over
/// 1 m gives 0.13 deg), so by default a constant curvature is fitted too (fit_curvature;
/// the lever arm comes from the setup's offsets), and a drive whose heading changes by more
/// than max_heading_change_rad is refused.
///
/// Turn in place. With the mount known, floor points are taken relative to the camera's
/// foot point (robot axes). A rotation by theta_k about the rotation centre c (the foot
/// point's position in the robot frame, i.e. (offset_m, lateral_offset_m)) moves them as
/// p_prev = R(theta_k) (p_cur + c) - c. The same kind of fit over c and every theta_k.
/// The centre's own motion, from free per-frame rigid fits, must stay below
/// max_centre_drift_m (else: turning while driving).
///
/// Both drives (calibrate_mount()): the two fits alternate (the straight fit's curvature
/// needs the centre, the turn needs the mount), then one fit of both at unit height refines
/// everything (joint_fit): the turn's flow sees pitch and roll too. In simulation (mpeg4
/// 320x240, four mounts) that took the roll from up to 0.1 deg and the lateral offset from
/// up to 3 mm off to 0.01 deg and 0.4 mm.
///
/// The frame's border blocks are left out by default (use_border_blocks), and the caller
/// should measure the vectors to convergence: mvnav-calibrate refines them with 8
/// Lucas-Kanade steps, as a turn's vectors otherwise lean toward the seed's guessed centre.
///
/// Input fields hold one displayed frame of motion per vector (MotionNormaliser,
/// vector_refine.hpp); only past vectors are used, each at its measured point (block centre
/// plus texture centroid when the field has them). I-frames, fields with an unknown type and
/// no vectors, and fields with fewer than min_vectors usable vectors carry no measurement:
/// their straight step is interpolated from the neighbours.
///
/// Pure: no I/O, no clocks. Not a stream API: all the fields of a run at once.
#include "mvnav/camera.hpp"
#include "mvnav/export.hpp"
#include "mvnav/motion_field.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <numbers>
#include <optional>
#include <span>
#include <string>

namespace mvnav {

/// Outcome of a calibration. Only kOk carries an estimate to use; the others say why in
/// the estimate's `detail`.
enum class CalibrationStatus : std::uint8_t {
  kOk,              ///< estimated
  kTooFewFrames,    ///< fewer than min_moving_frames frames with min_vectors usable vectors
  kTooShort,        ///< the straight drive is shorter than min_distance_m, or moved the image
                    ///< in fewer than min_moving_frames frames
  kNotStraight,     ///< the straight drive turned or drifted sideways beyond the limits
  kTurnTooSmall,    ///< the turn is smaller than min_turn_rad
  kNotInPlace,      ///< the rotation centre moved during the turn (turning while driving)
  kDegenerate,      ///< the drive does not separate the parameters (e.g. a camera looking
                    ///< straight down: roll and mount yaw are then the same rotation)
  kNoConvergence,   ///< the fit did not converge within max_iterations
};

/// "ok", "too few frames", "too short", "not straight", "turn too small", "not in place",
/// "degenerate", "no convergence".
[[nodiscard]] MVNAV_API const char* to_string(CalibrationStatus status) noexcept;

/// Parameters of the mount calibration. Use designated initialisers.
struct MVNAV_API MountCalibrationParams {
  /// Vectors whose block centre row v >= eval_top_fraction * H are used, [0, 1). As
  /// PlanarParams: far rows carry a large floor error per px and little information.
  double eval_top_fraction = 0.4;
  int min_vectors = 12;              ///< a field with fewer usable vectors is not measured (>= 3)
  /// Drop vectors whose reference block leaves the frame by more than this, px (>= 0):
  /// encoders clip them (ALGORITHMS.md §6).
  double leaving_tolerance_px = 2.0;
  /// Also use the blocks on the frame's border (first and last column, last row). Off by
  /// default: their vectors read the motion short and the fit turns that into a mount error
  /// (docs/decisions.md).
  bool use_border_blocks = false;
  /// A frame "moves" when the fitted motion displaces its points by at least this RMS, px (> 0).
  double min_motion_px = 0.5;
  int min_moving_frames = 10;        ///< fewer moving frames: kTooFewFrames / kTooShort (>= 2)
  double min_distance_m = 0.2;       ///< a shorter straight drive: kTooShort (> 0)
  /// Fit a constant curvature of the straight drive along with the mount (see the file
  /// comment); false: a pure translation (lower variance for a drive known to be straight).
  bool fit_curvature = true;
  /// The straight drive's heading change (free per-frame fits) beyond this: kNotStraight, rad (> 0).
  double max_heading_change_rad = 3.0 * std::numbers::pi / 180.0;
  /// The camera's path leaving the chord between its ends by more than this share of the
  /// distance: kNotStraight (> 0).
  double max_lateral_deviation = 0.02;
  double min_turn_rad = 30.0 * std::numbers::pi / 180.0;  ///< a smaller turn: kTurnTooSmall (> 0)
  /// The rotation centre moving further than this during the turn: kNotInPlace, m (> 0).
  double max_centre_drift_m = 0.01;
  /// The rotation centre found further than this from the setup's: kNotInPlace, m (> 0).
  /// A drive on an arc of constant radius r is indistinguishable from a turn about a point r
  /// to the side; this catches it unless the setup's guess is as far off.
  double max_centre_shift_m = 0.15;
  /// calibrate_mount() with a turn: end with one fit of both drives together (mount, centre,
  /// curvature, every frame's step or rotation); the turn adds its own view of pitch and roll.
  bool joint_fit = true;
  int max_iterations = 60;           ///< Levenberg-Marquardt iterations (>= 1)
  double cauchy_c = 2.3849;          ///< Cauchy constant in robust sigmas (> 0; 95 % Gaussian efficiency)
  /// Floor of each frame's robust residual sigma, px (> 0): exact fields stay weighted evenly.
  double min_sigma_px = 0.02;
  double inlier_sigma = 3.0;         ///< a vector is an inlier when |residual| < this * sigma (> 0)

  /// Throws ConfigError naming the field when a value is out of range.
  void validate() const;
};

/// One standard deviation of each mount estimate.
struct MountSigma {
  double height_m = 0.0;
  double pitch_rad = 0.0;
  double roll_rad = 0.0;
  double yaw_rad = 0.0;
};

/// What calibrate_mount_straight() found.
struct MVNAV_API MountEstimate {
  CalibrationStatus status = CalibrationStatus::kTooFewFrames;
  std::string detail{};  ///< why, with the numbers, unless kOk
  /// The initial setup with height_m, axis_distance_m (the pitch), roll_rad and yaw_rad
  /// estimated (the rest kept); the initial setup itself unless an estimate was made.
  CameraSetup setup{};
  /// Uncertainty: the fit's covariance (each frame's robust sigma), widened where the two
  /// halves of the drive disagree more (half the difference of their estimates).
  MountSigma sigma{};
  /// Covariance of (pitch, roll, yaw) from the fit alone, rad^2.
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  double curvature_per_m = 0.0;      ///< fitted constant curvature (fit_curvature), 1/m, + = left
  double heading_change_rad = 0.0;   ///< over the drive, from free per-frame fits, rad
  double lateral_deviation_m = 0.0;  ///< largest distance of the camera's path from its chord, m
  double rms_px = 0.0;               ///< RMS residual of the inliers, px
  int frames = 0;                    ///< fields given
  int frames_used = 0;               ///< fields measured (with min_vectors usable vectors)
  int moving_frames = 0;             ///< of which moving (min_motion_px)
  int frames_interpolated = 0;       ///< fields without a measurement inside the drive
  int vectors = 0;                   ///< usable vectors of the measured fields
  int inliers = 0;
  int iterations = 0;
};

/// What calibrate_rotation_centre() found.
struct MVNAV_API CentreEstimate {
  CalibrationStatus status = CalibrationStatus::kTooFewFrames;
  std::string detail{};  ///< why, with the numbers, unless kOk
  /// The mount given with offset_m and lateral_offset_m estimated (unchanged unless estimated).
  CameraSetup setup{};
  double offset_sigma_m = 0.0;          ///< the fit's, and the mount's share when given
  double lateral_offset_sigma_m = 0.0;
  Eigen::Matrix2d covariance = Eigen::Matrix2d::Zero();  ///< of (offset, lateral offset), m^2, likewise
  double turn_rad = 0.0;          ///< the turn measured, counter-clockwise +, rad
  double centre_drift_m = 0.0;    ///< farthest the rotation centre moved from its start, m
  double rms_px = 0.0;            ///< RMS residual of the inliers, px
  int frames = 0;
  int frames_used = 0;
  int vectors = 0;
  int inliers = 0;
  int iterations = 0;
};

/// Height, pitch, roll and mount yaw from a straight drive (see the file comment).
/// @param fields  the drive's fields in display order, one frame of motion per vector
/// @param initial the starting guess: lens (view angles or intrinsics), frame size and the
///                mount as configured; offsets give the curvature fit's lever arm
/// @param distance_m  the straight-line distance driven, m (> 0): start to end
/// Throws ConfigError for invalid params, setup or distance, or a field whose frame size
/// differs from the setup's; data-dependent refusals are statuses.
[[nodiscard]] MVNAV_API MountEstimate calibrate_mount_straight(std::span<const MotionField> fields, const CameraSetup& initial,
                                                     double distance_m, const MountCalibrationParams& params = {});

/// The rotation centre (offset_m, lateral_offset_m) from a turn in place, for a camera whose
/// height, pitch, roll, yaw and lens `mount` gives (e.g. calibrate_mount_straight()'s setup);
/// its offsets are the starting guess. `mount_sigma` (optional): the mount's uncertainty,
/// carried into the offsets' (the fit again with each mount value one sigma off: a height
/// error scales the centre, an angle error moves it). Throws as calibrate_mount_straight().
[[nodiscard]] MVNAV_API CentreEstimate calibrate_rotation_centre(std::span<const MotionField> fields, const CameraSetup& mount,
                                                       const MountCalibrationParams& params = {},
                                                       const MountSigma* mount_sigma = nullptr);

/// Both drives together: the straight drive's mount, the turn's rotation centre, then each
/// again with the other's result (the straight fit's curvature uses the centre as its lever
/// arm, and the turn uses the mount), `rounds` times (>= 1).
struct MVNAV_API MountCalibration {
  MountEstimate mount{};
  std::optional<CentreEstimate> centre{};  ///< when a turn was given
  /// The calibrated setup: the mount's, with the centre's offsets when the turn gave them.
  CameraSetup setup{};
  /// True when the mount and (if a turn was given) the centre are kOk.
  [[nodiscard]] bool ok() const noexcept {
    return mount.status == CalibrationStatus::kOk && (!centre || centre->status == CalibrationStatus::kOk);
  }
};

/// calibrate_mount_straight() and, when `turn` is not empty, calibrate_rotation_centre() (with
/// the mount's uncertainty), alternated as MountCalibration says. Stops at the first refusal. Throws as they do.
[[nodiscard]] MVNAV_API MountCalibration calibrate_mount(std::span<const MotionField> straight, std::span<const MotionField> turn,
                                               const CameraSetup& initial, double distance_m,
                                               const MountCalibrationParams& params = {}, int rounds = 2);

}  // namespace mvnav
