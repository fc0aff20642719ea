#include "catch.hpp"

#include "mvnav/error.hpp"
#include "mvnav/sim/trajectory.hpp"

#include <cmath>
#include <numbers>

using mvnav::Pose2;
using mvnav::sim::integrate_arc;
using mvnav::sim::Segment;
using mvnav::sim::Trajectory;

namespace {
constexpr double kPi = std::numbers::pi;
}

TEST_CASE("integrate_arc matches the closed-form circular arc", "[sim][trajectory]") {
  // From the origin: x = v/w sin(wt), y = v/w (1 - cos(wt)), yaw = wt.
  for (const double v : {0.05, 0.25, -0.1}) {
    for (const double w : {0.3, -0.7, 2.0, 1e-3}) {
      for (const double t : {0.1, 1.0, 3.7, 12.0}) {
        const Pose2 p = integrate_arc({}, v, w, t);
        CHECK(p.x_m == Approx(v / w * std::sin(w * t)).margin(1e-12));
        CHECK(p.y_m == Approx(v / w * (1.0 - std::cos(w * t))).margin(1e-12));
        CHECK(p.yaw_rad == Approx(w * t).margin(1e-15));
      }
    }
  }
}

TEST_CASE("integrate_arc from a general start pose is the arc rotated into that pose", "[sim][trajectory]") {
  const Pose2 start{1.5, -0.4, 2.3};
  const double v = 0.2, w = -0.45, t = 2.5;
  const Pose2 local = integrate_arc({}, v, w, t);
  const Pose2 p = integrate_arc(start, v, w, t);
  const double c = std::cos(start.yaw_rad), s = std::sin(start.yaw_rad);
  CHECK(p.x_m == Approx(start.x_m + c * local.x_m - s * local.y_m).margin(1e-12));
  CHECK(p.y_m == Approx(start.y_m + s * local.x_m + c * local.y_m).margin(1e-12));
  CHECK(p.yaw_rad == Approx(start.yaw_rad + w * t));
}

TEST_CASE("integrate_arc: straight lines, turns on the spot and w -> 0 are exact and continuous",
          "[sim][trajectory]") {
  const Pose2 straight = integrate_arc({0.0, 0.0, kPi / 2}, 0.3, 0.0, 2.0);
  CHECK(straight.x_m == Approx(0.0).margin(1e-15));
  CHECK(straight.y_m == Approx(0.6).margin(1e-15));
  const Pose2 spin = integrate_arc({0.2, 0.1, 0.0}, 0.0, 1.0, 3.0);
  CHECK(spin.x_m == 0.2);
  CHECK(spin.y_m == 0.1);
  CHECK(spin.yaw_rad == Approx(3.0));
  // Either side of the series/closed-form switch (|w dt / 2| = 1e-4) the arc is exact:
  // y = v/w (1 - cos(w t)) = 2 v/w sin^2(w t / 2), written without cancellation.
  for (const double w : {0.99e-4, 1.01e-4, 1e-7}) {
    const Pose2 a = integrate_arc({}, 0.2, w, 2.0);
    CHECK(a.x_m == Approx(0.2 / w * std::sin(w * 2.0)).epsilon(1e-14));
    CHECK(a.y_m == Approx(2 * 0.2 / w * std::pow(std::sin(w * 1.0), 2)).epsilon(1e-12));
  }
}

TEST_CASE("integrating in steps equals integrating at once", "[sim][trajectory]") {
  Pose2 p{};
  for (int i = 0; i < 100; ++i) p = integrate_arc(p, 0.15, 0.4, 0.05);
  const Pose2 q = integrate_arc({}, 0.15, 0.4, 5.0);
  CHECK(p.x_m == Approx(q.x_m).margin(1e-12));
  CHECK(p.y_m == Approx(q.y_m).margin(1e-12));
  CHECK(p.yaw_rad == Approx(q.yaw_rad).margin(1e-12));
}

TEST_CASE("Trajectory stands still, drives its segments in order, then stands still", "[sim][trajectory]") {
  const Trajectory tr({{0.1, 0.0, 2.0}, {0.0, kPi / 4, 2.0}, {0.05, 0.2, 1.0}}, 0.5, 1.5);
  CHECK(tr.duration_s() == Approx(7.0));
  CHECK(tr.pose_at(-1.0) == Pose2{});
  CHECK(tr.pose_at(0.0) == Pose2{});
  CHECK(tr.pose_at(0.5) == Pose2{});
  CHECK(tr.velocity_at(0.25).v_m_s == 0.0);
  CHECK(tr.velocity_at(0.5).v_m_s == 0.1);  // boundaries belong to the later segment
  // Mid first segment: straight ahead.
  CHECK(tr.pose_at(1.5).x_m == Approx(0.1));
  CHECK(tr.pose_at(1.5).y_m == 0.0);
  // End of the turn on the spot: (0.2, 0) facing 90 degrees.
  const Pose2 after_turn = tr.pose_at(4.5);
  CHECK(after_turn.x_m == Approx(0.2));
  CHECK(after_turn.yaw_rad == Approx(kPi / 2));
  CHECK(tr.velocity_at(3.0).w_rad_s == Approx(kPi / 4));
  // Third segment is an arc from that pose.
  const Pose2 end = integrate_arc(after_turn, 0.05, 0.2, 1.0);
  CHECK(tr.pose_at(5.5).x_m == Approx(end.x_m));
  CHECK(tr.pose_at(5.5).y_m == Approx(end.y_m));
  CHECK(tr.pose_at(6.0).yaw_rad == Approx(end.yaw_rad));
  CHECK(tr.pose_at(100.0).x_m == Approx(end.x_m));
  CHECK(tr.velocity_at(6.0).v_m_s == 0.0);
  // Continuity at a segment boundary.
  const Pose2 before = tr.pose_at(2.5 - 1e-9);
  const Pose2 after = tr.pose_at(2.5 + 1e-9);
  CHECK(std::abs(before.x_m - after.x_m) < 1e-9);
  CHECK(std::abs(before.yaw_rad - after.yaw_rad) < 1e-8);
}

TEST_CASE("Trajectory yaw is continuous: a full circle ends at 2 pi at the start point", "[sim][trajectory]") {
  const double w = 2 * kPi / 10.0;
  const Trajectory tr({{0.1, w, 10.0}}, 0.0, 0.0);
  const Pose2 end = tr.pose_at(10.0);
  CHECK(end.x_m == Approx(0.0).margin(1e-12));
  CHECK(end.y_m == Approx(0.0).margin(1e-12));
  CHECK(end.yaw_rad == Approx(2 * kPi));
  // Half way round the circle of radius v/w, on the far side (y = 2 r).
  CHECK(tr.pose_at(5.0).y_m == Approx(2 * 0.1 / w));
}

TEST_CASE("Trajectory frame count covers start to end inclusive", "[sim][trajectory]") {
  const Trajectory tr({{0.1, 0.0, 2.0}}, 0.5, 0.5);
  CHECK(tr.frame_count(10.0) == 31);  // t = 0, 0.1, ..., 3.0
  CHECK(tr.frame_count(3.0) == 10);   // t = 0 .. 3.0 in steps of 1/3
  CHECK(Trajectory().frame_count(10.0) == 1);
  CHECK(Trajectory().pose_at(1.0) == Pose2{});
}

TEST_CASE("Trajectory refuses nonsense", "[sim][trajectory]") {
  CHECK_THROWS_AS(Trajectory({{0.1, 0.0, -1.0}}, 0.0, 0.0), mvnav::ConfigError);
  CHECK_THROWS_AS(Trajectory({{0.1, 0.0, 0.0}}, 0.0, 0.0), mvnav::ConfigError);
  CHECK_THROWS_AS(Trajectory({{std::nan(""), 0.0, 1.0}}, 0.0, 0.0), mvnav::ConfigError);
  CHECK_THROWS_AS(Trajectory({{0.1, INFINITY, 1.0}}, 0.0, 0.0), mvnav::ConfigError);
  CHECK_THROWS_AS(Trajectory({}, -0.5, 0.0), mvnav::ConfigError);
  CHECK_THROWS_AS(Trajectory({}, 0.0, std::nan("")), mvnav::ConfigError);
  try {
    Trajectory({{0.1, 0.0, 1.0}, {0.1, 0.0, -2.0}}, 0.0, 0.0);
    FAIL("no exception");
  } catch (const mvnav::ConfigError& e) {
    CHECK_THAT(e.what(), Catch::Contains("segment 2") && Catch::Contains("duration"));
  }
}
