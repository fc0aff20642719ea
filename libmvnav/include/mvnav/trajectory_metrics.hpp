#pragma once
/// @file trajectory_metrics.hpp  Trajectory error metrics with the definitions of evo's APE
/// and RPE (github.com/MichaelGrupp/evo), in 2-D, written from the definitions.
///
/// Conventions. An estimate P_0..P_{n-1} and a reference (ground truth) Q_0..Q_{n-1} are
/// time-associated sequences of planar poses T_world_body (mvnav::Pose2: metres, radians):
/// P_i and Q_i describe the same instant. For a pose T = (R(psi), t):
///   trans(T) = t,  angle(T) = |wrap(psi)| (the rotation angle of R, in [0, pi]).
///
/// Pure: Eigen + std, no I/O, no globals. All functions are thread-safe (no shared state).
/// Misuse (different lengths, empty input, non-finite poses, delta <= 0) throws
/// mvnav::ConfigError naming the argument; data-dependent non-answers (a path shorter than
/// the RPE delta) give an empty result with NaN statistics, never zeros.
#include "mvnav/export.hpp"
#include "mvnav/pose2.hpp"

#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

namespace mvnav {

/// Summary statistics of a set of non-negative errors e_1..e_N (same as evo's):
///   rmse   = sqrt( (1/N) sum e_k^2 )
///   mean   = (1/N) sum e_k
///   median = middle value of the sorted e_k (mean of the two middle values for even N)
///   std    = sqrt( (1/N) sum (e_k - mean)^2 )   (population standard deviation, numpy's std)
///   min, max.
/// With N = 0 every value is NaN and count is 0 (no data is never "no error").
struct ErrorStats {
  std::size_t count = 0;
  double rmse = 0.0;
  double mean = 0.0;
  double median = 0.0;
  double std = 0.0;
  double min = 0.0;
  double max = 0.0;
};

/// Statistics of `errors` as defined at ErrorStats. Non-finite entries are kept (they make
/// the result non-finite: a NaN error must not disappear from a summary).
/// @return count 0 and NaN values for an empty span.
[[nodiscard]] MVNAV_API ErrorStats error_stats(std::span<const double> errors);

/// How the estimate is aligned to the reference before APE.
enum class TrajectoryAlignment : std::uint8_t {
  /// No alignment: both trajectories are expressed in the same world frame (e.g. both start
  /// at the origin, as a dead-reckoning run does). T_align = identity.
  kNone,
  /// Align the first poses: T_align = Q_0 P_0^-1 (evo's --align_origin).
  kOrigin,
  /// Least-squares rigid alignment of the positions without scale (Umeyama/Kabsch in 2-D,
  /// evo's --align): see align_se2().
  kSe2,
};

/// Least-squares SE(2) alignment of the estimate's positions to the reference's (Umeyama 1991
/// without scale, in 2-D). Finds T_align = (R(theta), t) minimising
///   sum_i | q_i - (R(theta) p_i + t) |^2,   p_i = trans(P_i), q_i = trans(Q_i).
/// Closed form: with centroids p_bar, q_bar and centred a_i = p_i - p_bar, b_i = q_i - q_bar,
///   theta = atan2( sum_i (a_i x b_i), sum_i (a_i . b_i) ),   t = q_bar - R(theta) p_bar,
/// where a x b = a.x b.y - a.y b.x. If all estimate positions coincide (or the sums vanish)
/// theta is undetermined and 0 is used (translation-only alignment).
/// @return T_align as a Pose2 (apply it as compose(T_align, P_i)).
/// Preconditions (ConfigError otherwise): same non-zero length, finite poses.
[[nodiscard]] MVNAV_API Pose2 align_se2(std::span<const Pose2> estimate, std::span<const Pose2> reference);

/// Absolute pose error (evo APE) of each pose, after alignment P'_i = T_align P_i:
///   E_i = Q_i^-1 P'_i,
///   translation_m[i] = |trans(E_i)| = |trans(Q_i) - trans(P'_i)|   (metres),
///   rotation_deg[i]  = angle(E_i) = |wrap(psi'_i - psi_ref_i)|      (degrees).
struct ApeResult {
  Pose2 alignment;                    ///< T_align applied to the estimate
  std::vector<double> translation_m;  ///< per pose, m
  std::vector<double> rotation_deg;   ///< per pose, deg
  ErrorStats translation_stats_m;     ///< statistics of translation_m
  ErrorStats rotation_stats_deg;      ///< statistics of rotation_deg
};

/// APE of `estimate` against `reference` (definitions at ApeResult).
/// Preconditions (ConfigError otherwise): same non-zero length, finite poses.
[[nodiscard]] MVNAV_API ApeResult absolute_pose_error(std::span<const Pose2> estimate,
                                            std::span<const Pose2> reference,
                                            TrajectoryAlignment alignment = TrajectoryAlignment::kNone);

/// One RPE segment (i, j) and its relative pose error
///   E_ij = (Q_i^-1 Q_j)^-1 (P_i^-1 P_j),
/// with d_ij = reference path length from i to j (sum of |trans(Q_k+1) - trans(Q_k)|, k = i..j-1).
struct RpeSegment {
  std::size_t i = 0;                 ///< first pose index
  std::size_t j = 0;                 ///< last pose index (j > i)
  double distance_m = 0.0;           ///< d_ij, m (>= delta_m)
  double translation_m = 0.0;        ///< |trans(E_ij)|, m
  double rotation_deg = 0.0;         ///< angle(E_ij), deg
  double translation_pct = 0.0;      ///< 100 |trans(E_ij)| / d_ij, % of distance
  double rotation_deg_per_m = 0.0;   ///< angle(E_ij) / d_ij, deg/m
};

/// Relative pose error over consecutive segments of delta_m reference path length.
struct RpeResult {
  std::vector<RpeSegment> segments;
  ErrorStats translation_stats_pct;      ///< of RpeSegment::translation_pct
  ErrorStats rotation_stats_deg_per_m;   ///< of RpeSegment::rotation_deg_per_m
  ErrorStats translation_stats_m;        ///< of RpeSegment::translation_m
  ErrorStats rotation_stats_deg;         ///< of RpeSegment::rotation_deg
};

/// Segment boundaries for RPE by reference path length (evo's --delta D --delta_unit m,
/// consecutive pairs). Boundary b_0 = 0; b_{k+1} is the first index after b_k at which the
/// reference path length accumulated since b_k reaches delta_m (>=). Segments are
/// (b_0, b_1), (b_1, b_2), ... Note: evo's consecutive mode takes its first boundary at the
/// first pose past delta (so drops the first segment); here the first segment starts at
/// pose 0, which a dead-reckoning run that starts at the origin wants. The per-segment error
/// is defined exactly as evo's.
/// @return the boundary pairs; empty if the whole path is shorter than delta_m.
/// Preconditions (ConfigError otherwise): non-empty, finite poses, finite delta_m > 0.
[[nodiscard]] MVNAV_API std::vector<std::pair<std::size_t, std::size_t>> rpe_segments_by_path(
    std::span<const Pose2> reference, double delta_m);

/// RPE of `estimate` against `reference` over segments of delta_m reference path length
/// (rpe_segments_by_path; per-segment definitions at RpeSegment). Independent of any rigid
/// transform of either whole trajectory, so no alignment is needed.
/// @return an empty segment list and NaN statistics when the path is shorter than delta_m.
/// Preconditions (ConfigError otherwise): same non-zero length, finite poses, finite delta_m > 0.
[[nodiscard]] MVNAV_API RpeResult relative_pose_error(std::span<const Pose2> estimate,
                                            std::span<const Pose2> reference, double delta_m);

/// Path length sum_{k} |trans(T_{k+1}) - trans(T_k)|, m (0 for fewer than two poses).
/// Precondition (ConfigError otherwise): finite poses.
[[nodiscard]] MVNAV_API double path_length_m(std::span<const Pose2> poses);

/// End-point (return) error: the last poses compared without alignment (both trajectories
/// start in the same world frame, as a dead-reckoning run does).
struct MVNAV_API EndPointError {
  double translation_m = 0.0;    ///< |trans(Q_last) - trans(P_last)|, m
  double rotation_deg = 0.0;     ///< |wrap(psi_P_last - psi_Q_last)|, deg
  double path_length_m = 0.0;    ///< reference path length, m
  double translation_pct = 0.0;  ///< 100 translation_m / path_length_m (NaN for a zero-length path)
};

/// End-point error of `estimate` against `reference` (definitions at EndPointError).
/// Preconditions (ConfigError otherwise): same non-zero length, finite poses.
[[nodiscard]] MVNAV_API EndPointError end_point_error(std::span<const Pose2> estimate,
                                            std::span<const Pose2> reference);

}  // namespace mvnav
