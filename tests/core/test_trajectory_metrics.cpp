// Trajectory metrics (evo's APE and RPE in 2-D, end-point error, path length) against
// hand-computed values and closed-form truths of constructed trajectories.
#include "catch.hpp"

#include "mvnav/error.hpp"
#include "mvnav/pose2.hpp"
#include "mvnav/trajectory_metrics.hpp"

#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

using mvnav::ConfigError;
using mvnav::Pose2;
using mvnav::TrajectoryAlignment;

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

/// Integrates body-frame steps (forward_m, yaw_rad per step): pose_{k+1} = pose_k * step_k.
std::vector<Pose2> integrate(const std::vector<Pose2>& steps, Pose2 start = {}) {
  std::vector<Pose2> poses{start};
  for (const Pose2& s : steps) poses.push_back(mvnav::compose(poses.back(), s));
  return poses;
}

/// A curved, non-degenerate reference: 1 m straight, a 90 deg left arc, 1.5 m straight, a
/// right arc, in 0.05 m steps.
std::vector<Pose2> curvy_reference() {
  std::vector<Pose2> steps;
  for (int k = 0; k < 20; ++k) steps.push_back({0.05, 0.0, 0.0});
  for (int k = 0; k < 30; ++k) steps.push_back({0.05, 0.0, 3.0 * kDeg});
  for (int k = 0; k < 30; ++k) steps.push_back({0.05, 0.0, 0.0});
  for (int k = 0; k < 25; ++k) steps.push_back({0.05, 0.0, -2.0 * kDeg});
  return integrate(steps);
}

/// A straight line along x in exact binary steps.
std::vector<Pose2> straight_reference(int n_steps, double step_m) {
  std::vector<Pose2> poses;
  for (int k = 0; k <= n_steps; ++k) poses.push_back({k * step_m, 0.0, 0.0});
  return poses;
}

std::string config_error_text(const auto& fn) {
  try {
    fn();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no ConfigError thrown)";
}

double max_of(const std::vector<double>& v) {
  double m = 0.0;
  for (const double x : v) m = std::max(m, x);
  return m;
}

}  // namespace

TEST_CASE("error statistics match hand-computed values", "[metrics]") {
  // e = {0, 0.1, 0.3}: rmse sqrt(0.1/3), mean 0.4/3, median 0.1, std sqrt(0.1/3 - (0.4/3)^2).
  const std::vector<double> odd{0.3, 0.0, 0.1};
  const auto s = mvnav::error_stats(odd);
  CHECK(s.count == 3);
  CHECK(s.rmse == Approx(0.18257418583505536).epsilon(1e-12));
  CHECK(s.mean == Approx(0.13333333333333333).epsilon(1e-12));
  CHECK(s.median == Approx(0.1).epsilon(1e-12));
  CHECK(s.std == Approx(0.12472191289246473).epsilon(1e-12));
  CHECK(s.min == 0.0);
  CHECK(s.max == 0.3);

  // Even count: the median is the mean of the two middle values.
  const std::vector<double> even{4.0, 1.0, 3.0, 2.0};
  const auto e = mvnav::error_stats(even);
  CHECK(e.median == Approx(2.5));
  CHECK(e.std == Approx(std::sqrt(1.25)));  // deviations 1.5, 0.5, 0.5, 1.5

  // No data is never "no error".
  const auto none = mvnav::error_stats({});
  CHECK(none.count == 0);
  CHECK(std::isnan(none.rmse));
  CHECK(std::isnan(none.mean));
  CHECK(std::isnan(none.median));
  CHECK(std::isnan(none.max));
}

TEST_CASE("identical trajectories give zero APE, RPE and end-point error", "[metrics]") {
  const auto ref = curvy_reference();
  for (const auto align : {TrajectoryAlignment::kNone, TrajectoryAlignment::kOrigin, TrajectoryAlignment::kSe2}) {
    const auto ape = mvnav::absolute_pose_error(ref, ref, align);
    CHECK(ape.translation_stats_m.count == ref.size());
    CHECK(ape.translation_stats_m.max == Approx(0.0).margin(1e-12));
    CHECK(ape.rotation_stats_deg.max == Approx(0.0).margin(1e-9));
  }
  const auto rpe = mvnav::relative_pose_error(ref, ref, 1.0);
  REQUIRE(rpe.segments.size() == 5);  // 5.25 m of path
  CHECK(rpe.translation_stats_pct.max == Approx(0.0).margin(1e-10));
  CHECK(rpe.rotation_stats_deg_per_m.max == Approx(0.0).margin(1e-9));
  const auto end = mvnav::end_point_error(ref, ref);
  CHECK(end.translation_m == Approx(0.0).margin(1e-12));
  CHECK(end.path_length_m == Approx(5.25).epsilon(1e-12));
}

TEST_CASE("a constant position offset is the APE without alignment and vanishes with it", "[metrics]") {
  const auto ref = curvy_reference();
  std::vector<Pose2> est = ref;
  for (auto& p : est) {
    p.x_m += 0.10;
    p.y_m -= 0.05;
  }
  const double offset = std::hypot(0.10, 0.05);

  const auto none = mvnav::absolute_pose_error(est, ref, TrajectoryAlignment::kNone);
  for (const double e : none.translation_m) CHECK(e == Approx(offset).epsilon(1e-12));
  CHECK(none.translation_stats_m.rmse == Approx(offset).epsilon(1e-12));
  CHECK(none.translation_stats_m.std == Approx(0.0).margin(1e-12));
  CHECK(none.rotation_stats_deg.max == Approx(0.0).margin(1e-9));

  for (const auto align : {TrajectoryAlignment::kOrigin, TrajectoryAlignment::kSe2}) {
    const auto aligned = mvnav::absolute_pose_error(est, ref, align);
    CHECK(aligned.translation_stats_m.max == Approx(0.0).margin(1e-12));
    CHECK(aligned.alignment.x_m == Approx(-0.10).epsilon(1e-12));
    CHECK(aligned.alignment.y_m == Approx(0.05).epsilon(1e-12));
    CHECK(aligned.alignment.yaw_rad == Approx(0.0).margin(1e-12));
  }
  // A pure translation never changes relative motion.
  CHECK(mvnav::relative_pose_error(est, ref, 1.0).translation_stats_pct.max == Approx(0.0).margin(1e-10));
}

TEST_CASE("a rigidly moved copy gives zero APE after SE(2) alignment and zero RPE", "[metrics]") {
  const auto ref = curvy_reference();
  const Pose2 T{0.5, -0.2, 30.0 * kDeg};  // est = T * ref
  std::vector<Pose2> est;
  for (const auto& p : ref) est.push_back(mvnav::compose(T, p));

  const auto none = mvnav::absolute_pose_error(est, ref, TrajectoryAlignment::kNone);
  CHECK(none.translation_stats_m.min > 0.1);
  CHECK(none.rotation_stats_deg.min == Approx(30.0).epsilon(1e-9));

  const auto se2 = mvnav::absolute_pose_error(est, ref, TrajectoryAlignment::kSe2);
  CHECK(se2.translation_stats_m.max == Approx(0.0).margin(1e-12));
  CHECK(se2.rotation_stats_deg.max == Approx(0.0).margin(1e-9));
  const Pose2 T_inv = T.inverse();
  CHECK(se2.alignment.x_m == Approx(T_inv.x_m).epsilon(1e-12));
  CHECK(se2.alignment.y_m == Approx(T_inv.y_m).epsilon(1e-12));
  CHECK(se2.alignment.yaw_rad == Approx(T_inv.yaw_rad).epsilon(1e-12));

  const auto origin = mvnav::absolute_pose_error(est, ref, TrajectoryAlignment::kOrigin);
  CHECK(origin.translation_stats_m.max == Approx(0.0).margin(1e-12));

  const auto rpe = mvnav::relative_pose_error(est, ref, 1.0);
  CHECK(rpe.translation_stats_m.max == Approx(0.0).margin(1e-12));
  CHECK(rpe.rotation_stats_deg.max == Approx(0.0).margin(1e-9));
}

TEST_CASE("SE(2) alignment is the least-squares optimum on noisy data", "[metrics]") {
  const auto ref = curvy_reference();
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.02);
  const Pose2 T{-1.0, 2.0, -70.0 * kDeg};
  std::vector<Pose2> est;
  for (const auto& p : ref) {
    Pose2 q = mvnav::compose(T, p);
    q.x_m += noise(rng);
    q.y_m += noise(rng);
    est.push_back(q);
  }
  const Pose2 A = mvnav::align_se2(est, ref);
  auto sse = [&](const Pose2& a) {
    double s = 0.0;
    for (std::size_t k = 0; k < ref.size(); ++k) {
      const Pose2 m = mvnav::compose(a, est[k]);
      s += std::pow(m.x_m - ref[k].x_m, 2) + std::pow(m.y_m - ref[k].y_m, 2);
    }
    return s;
  };
  const double best = sse(A);
  for (const Pose2 d : {Pose2{1e-3, 0, 0}, Pose2{-1e-3, 0, 0}, Pose2{0, 1e-3, 0}, Pose2{0, -1e-3, 0},
                        Pose2{0, 0, 1e-3}, Pose2{0, 0, -1e-3}}) {
    CHECK(sse(mvnav::compose(d, A)) > best);
  }
  // Close to the true inverse transform (noise 2 cm over 106 points).
  CHECK(A.yaw_rad == Approx(T.inverse().yaw_rad).margin(0.01));
  // APE rmse after alignment is the residual of that fit.
  const auto ape = mvnav::absolute_pose_error(est, ref, TrajectoryAlignment::kSe2);
  CHECK(ape.translation_stats_m.rmse == Approx(std::sqrt(best / static_cast<double>(ref.size()))).epsilon(1e-9));
}

TEST_CASE("a copy 1 % too long gives RPE translation 1 % and 0 deg/m", "[metrics]") {
  const auto ref = straight_reference(80, 0.125);  // 10 m
  std::vector<Pose2> est = ref;
  for (auto& p : est) p.x_m *= 1.01;

  const auto rpe = mvnav::relative_pose_error(est, ref, 1.0);
  REQUIRE(rpe.segments.size() == 10);
  for (const auto& seg : rpe.segments) {
    CHECK(seg.distance_m == Approx(1.0).epsilon(1e-12));
    CHECK(seg.translation_pct == Approx(1.0).epsilon(1e-9));
    CHECK(seg.rotation_deg_per_m == Approx(0.0).margin(1e-12));
  }
  CHECK(rpe.translation_stats_pct.rmse == Approx(1.0).epsilon(1e-9));
  CHECK(rpe.translation_stats_pct.std == Approx(0.0).margin(1e-9));

  const auto end = mvnav::end_point_error(est, ref);
  CHECK(end.translation_m == Approx(0.1).epsilon(1e-9));
  CHECK(end.translation_pct == Approx(1.0).epsilon(1e-9));
  // APE without alignment grows linearly: 1 % of the distance from the start.
  const auto ape = mvnav::absolute_pose_error(est, ref);
  CHECK(ape.translation_m.back() == Approx(0.1).epsilon(1e-9));
  CHECK(ape.translation_m[40] == Approx(0.05).epsilon(1e-9));
}

TEST_CASE("a constant yaw-rate bias gives the expected deg/m and chord error", "[metrics]") {
  // Reference: straight, 0.125 m steps. Estimate: the same steps, each also turning by
  // beta = b * 0.125 m (a bias of b rad/m). Per 1 m segment (8 steps) the rotation error is
  // 8 beta = b exactly, and the estimated chord in the segment's start frame is
  // 0.125 * sum_{k=0..7} (cos k beta, sin k beta) (closed-form geometric sums below).
  const double b = 2.0 * kDeg;  // rad/m
  const double step = 0.125;
  const double beta = b * step;
  std::vector<Pose2> steps(80, Pose2{step, 0.0, beta});
  const auto est = integrate(steps);
  const auto ref = straight_reference(80, step);

  const auto rpe = mvnav::relative_pose_error(est, ref, 1.0);
  REQUIRE(rpe.segments.size() == 10);
  const double half = 8.0 * beta / 2.0;
  const double sum_cos = std::sin(half) * std::cos(7.0 * beta / 2.0) / std::sin(beta / 2.0);
  const double sum_sin = std::sin(half) * std::sin(7.0 * beta / 2.0) / std::sin(beta / 2.0);
  const double chord_err = std::hypot(step * sum_cos - 1.0, step * sum_sin);
  for (const auto& seg : rpe.segments) {
    CHECK(seg.rotation_deg_per_m == Approx(2.0).epsilon(1e-9));
    CHECK(seg.translation_m == Approx(chord_err).epsilon(1e-6));
    CHECK(seg.translation_pct == Approx(100.0 * chord_err).epsilon(1e-6));
  }
  CHECK(rpe.rotation_stats_deg_per_m.mean == Approx(2.0).epsilon(1e-9));
  // APE rotation without alignment grows with distance: 20 deg after 10 m.
  const auto ape = mvnav::absolute_pose_error(est, ref);
  CHECK(ape.rotation_deg.back() == Approx(20.0).epsilon(1e-9));
  CHECK(mvnav::end_point_error(est, ref).rotation_deg == Approx(20.0).epsilon(1e-9));
}

TEST_CASE("a hand-computed RPE example", "[metrics]") {
  // Reference 0 -> 1 -> 2 m along x. The estimate turns by theta at the first metre and
  // then drives straight in its own heading: segment (0,1) has rotation error theta and no
  // translation error; segment (1,2) has translation error |(cos theta - 1, -sin theta)| =
  // 2 sin(theta/2) and no rotation error.
  const double theta = 0.1;
  const std::vector<Pose2> ref{{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  const std::vector<Pose2> est{{0, 0, 0}, {1, 0, theta}, {2, 0, theta}};
  const auto rpe = mvnav::relative_pose_error(est, ref, 1.0);
  REQUIRE(rpe.segments.size() == 2);
  CHECK(rpe.segments[0].i == 0);
  CHECK(rpe.segments[0].j == 1);
  CHECK(rpe.segments[1].i == 1);
  CHECK(rpe.segments[1].j == 2);
  CHECK(rpe.segments[0].translation_m == Approx(0.0).margin(1e-15));
  CHECK(rpe.segments[0].rotation_deg == Approx(5.729577951308232).epsilon(1e-12));
  CHECK(rpe.segments[1].translation_m == Approx(0.09995833854135666).epsilon(1e-12));
  CHECK(rpe.segments[1].translation_pct == Approx(9.995833854135666).epsilon(1e-12));
  CHECK(rpe.segments[1].rotation_deg == Approx(0.0).margin(1e-12));
  CHECK(rpe.translation_stats_pct.median == Approx(9.995833854135666 / 2.0).epsilon(1e-12));
  CHECK(rpe.rotation_stats_deg_per_m.max == Approx(5.729577951308232).epsilon(1e-12));

  // APE (no alignment) of the same pair: position errors {0, 0, 0}, yaw errors {0, theta, theta}.
  const auto ape = mvnav::absolute_pose_error(est, ref);
  CHECK(ape.translation_stats_m.max == 0.0);
  CHECK(ape.rotation_stats_deg.mean == Approx(2.0 / 3.0 * 5.729577951308232).epsilon(1e-12));
}

TEST_CASE("a hand-computed APE example", "[metrics]") {
  const std::vector<Pose2> ref{{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  const std::vector<Pose2> est{{0, 0, 0}, {1, 0.1, 0}, {2, 0.3, 0}};
  const auto ape = mvnav::absolute_pose_error(est, ref);
  REQUIRE(ape.translation_m.size() == 3);
  CHECK(ape.translation_m[1] == Approx(0.1).epsilon(1e-12));
  CHECK(ape.translation_m[2] == Approx(0.3).epsilon(1e-12));
  CHECK(ape.translation_stats_m.rmse == Approx(0.18257418583505536).epsilon(1e-12));
  CHECK(ape.translation_stats_m.median == Approx(0.1).epsilon(1e-12));
  // SE(2) alignment of three points: errors after alignment are smaller but not zero
  // (the estimate is not a rigid copy).
  const auto se2 = mvnav::absolute_pose_error(est, ref, TrajectoryAlignment::kSe2);
  CHECK(se2.translation_stats_m.rmse < ape.translation_stats_m.rmse);
  CHECK(se2.translation_stats_m.rmse > 0.001);
}

TEST_CASE("RPE segments follow the reference path length", "[metrics]") {
  // 0.25 m steps (exact in binary), 9 steps = 2.25 m: boundaries at 0, 4 and 8; the last
  // 0.25 m is not a full segment.
  const auto ref = straight_reference(9, 0.25);
  const auto segs = mvnav::rpe_segments_by_path(ref, 1.0);
  REQUIRE(segs.size() == 2);
  CHECK(segs[0] == std::pair<std::size_t, std::size_t>{0, 4});
  CHECK(segs[1] == std::pair<std::size_t, std::size_t>{4, 8});
  // The path, not the start-to-end distance, counts: a 4 m square (16 m) of 0.5 m steps
  // returns to its start yet has 16 one-metre segments.
  std::vector<Pose2> steps;
  for (int side = 0; side < 4; ++side) {
    for (int k = 0; k < 7; ++k) steps.push_back({0.5, 0.0, 0.0});
    steps.push_back({0.5, 0.0, kPi / 2.0});
  }
  const auto square = integrate(steps);
  CHECK(mvnav::path_length_m(square) == Approx(16.0).epsilon(1e-12));
  CHECK(std::hypot(square.back().x_m, square.back().y_m) == Approx(0.0).margin(1e-12));
  CHECK(mvnav::rpe_segments_by_path(square, 1.0).size() == 16);
  CHECK(mvnav::path_length_m(std::vector<Pose2>{}) == 0.0);

  // A path shorter than delta: no segments, NaN statistics (not zero error).
  const auto rpe = mvnav::relative_pose_error(ref, ref, 5.0);
  CHECK(rpe.segments.empty());
  CHECK(rpe.translation_stats_pct.count == 0);
  CHECK(std::isnan(rpe.translation_stats_pct.rmse));
}

TEST_CASE("square return error: end-point error of a drifting estimate", "[metrics]") {
  // 4 m square; the estimate's turns are 1 deg short each. Its end point is off by the
  // closed-form sum of the rotated sides; compare with the pose-by-pose composition.
  std::vector<Pose2> ref_steps;
  std::vector<Pose2> est_steps;
  for (int side = 0; side < 4; ++side) {
    for (int k = 0; k < 3; ++k) {
      ref_steps.push_back({1.0, 0.0, 0.0});
      est_steps.push_back({1.0, 0.0, 0.0});
    }
    ref_steps.push_back({1.0, 0.0, kPi / 2.0});
    est_steps.push_back({1.0, 0.0, kPi / 2.0 - kDeg});
  }
  const auto ref = integrate(ref_steps);
  const auto est = integrate(est_steps);
  // Side s runs along heading s * (90 - 1) deg, 4 m each.
  double x = 0.0;
  double y = 0.0;
  for (int s = 0; s < 4; ++s) {
    x += 4.0 * std::cos(s * (kPi / 2.0 - kDeg));
    y += 4.0 * std::sin(s * (kPi / 2.0 - kDeg));
  }
  const auto end = mvnav::end_point_error(est, ref);
  CHECK(end.translation_m == Approx(std::hypot(x, y)).epsilon(1e-9));
  CHECK(end.rotation_deg == Approx(4.0).epsilon(1e-9));
  CHECK(end.path_length_m == Approx(16.0).epsilon(1e-12));
  CHECK(end.translation_pct == Approx(100.0 * std::hypot(x, y) / 16.0).epsilon(1e-9));
  // RPE over 4 m sides: each side's rotation error is the 1 deg turn (0.25 deg/m).
  const auto rpe = mvnav::relative_pose_error(est, ref, 4.0);
  REQUIRE(rpe.segments.size() == 4);
  for (const auto& seg : rpe.segments) CHECK(seg.rotation_deg_per_m == Approx(0.25).epsilon(1e-9));
  CHECK(max_of(mvnav::absolute_pose_error(est, ref).rotation_deg) == Approx(4.0).epsilon(1e-9));
}

TEST_CASE("bad metric input throws ConfigError naming the field", "[metrics]") {
  const auto ref = straight_reference(8, 0.25);
  const std::vector<Pose2> shorter(ref.begin(), ref.end() - 1);
  const std::vector<Pose2> empty;

  auto msg = config_error_text([&] { (void)mvnav::absolute_pose_error(shorter, ref); });
  CHECK_THAT(msg, Catch::Contains("same length") && Catch::Contains("estimate 8") &&
                      Catch::Contains("reference 9"));
  msg = config_error_text([&] { (void)mvnav::relative_pose_error(shorter, ref, 1.0); });
  CHECK_THAT(msg, Catch::Contains("same length"));
  msg = config_error_text([&] { (void)mvnav::end_point_error(ref, shorter); });
  CHECK_THAT(msg, Catch::Contains("same length"));
  msg = config_error_text([&] { (void)mvnav::align_se2(shorter, ref); });
  CHECK_THAT(msg, Catch::Contains("same length"));

  msg = config_error_text([&] { (void)mvnav::absolute_pose_error(empty, empty); });
  CHECK_THAT(msg, Catch::Contains("must not be empty"));
  msg = config_error_text([&] { (void)mvnav::relative_pose_error(empty, empty, 1.0); });
  CHECK_THAT(msg, Catch::Contains("must not be empty"));
  msg = config_error_text([&] { (void)mvnav::rpe_segments_by_path(empty, 1.0); });
  CHECK_THAT(msg, Catch::Contains("reference must not be empty"));

  for (const double bad : {0.0, -1.0, std::nan("")}) {
    msg = config_error_text([&] { (void)mvnav::relative_pose_error(ref, ref, bad); });
    CHECK_THAT(msg, Catch::Contains("delta_m"));
    msg = config_error_text([&] { (void)mvnav::rpe_segments_by_path(ref, bad); });
    CHECK_THAT(msg, Catch::Contains("delta_m"));
  }

  std::vector<Pose2> with_nan = ref;
  with_nan[3].yaw_rad = std::nan("");
  msg = config_error_text([&] { (void)mvnav::absolute_pose_error(with_nan, ref); });
  CHECK_THAT(msg, Catch::Contains("estimate[3]"));
  msg = config_error_text([&] { (void)mvnav::relative_pose_error(ref, with_nan, 1.0); });
  CHECK_THAT(msg, Catch::Contains("reference[3]"));
}
