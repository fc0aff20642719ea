// Camera geometry against the thesis' formulas (Eq 4.1-4.11) and Table 4.2.
#include "catch.hpp"

#include "mvnav/camera.hpp"
#include "mvnav/error.hpp"
#include "mvnav/planar.hpp"
#include "mvnav/precipice.hpp"
#include "mvnav/vodometry.hpp"

#include <cmath>
#include <numbers>

using mvnav::deg_to_rad;
using mvnav::rad_to_deg;

TEST_CASE("thesis rig: tilt, focal length and vanishing point", "[core][camera]") {
  const mvnav::CameraModel cam(mvnav::CameraSetup{});
  CHECK(rad_to_deg(cam.tilt_rad()) == Approx(72.78).margin(0.005));  // Table 4.2
  CHECK(cam.fx_px() == Approx(160.0 / std::tan(deg_to_rad(35.5 / 2))).epsilon(1e-12));
  CHECK(cam.fx_px() == Approx(500.0).margin(1.0));
  // Vanishing point v_y = F tan(alpha) above the centre: 155 px (Table 4.2: 15.5 cm at 1 mm : 1 px).
  const double vy = cam.principal_point_px().y() - cam.horizon_v_px();
  CHECK(vy == Approx(cam.fy_px() * 0.31 / 1.00).epsilon(1e-12));
  CHECK(vy == Approx(155.0).margin(0.5));
}

TEST_CASE("bottom, middle and top rows see the floor distances of Eq 4.3-4.4", "[core][camera]") {
  const mvnav::CameraSetup s{};
  const mvnav::CameraModel cam(s);
  const double theta = std::atan(s.axis_distance_m / s.height_m);
  const double b = s.height_m * std::tan(theta - s.vfov_rad / 2);
  const double t = s.height_m * std::tan(theta + s.vfov_rad / 2);
  CHECK(b == Approx(0.5216).margin(0.0001));  // exact value from the formulas
  CHECK(t == Approx(4.7635).margin(0.0005));
  // Bottom edge of the image (v = H), centre column; the camera's foot point is at offset_m.
  const auto bottom = cam.floor_point_robot({160.0, 240.0});
  const auto middle = cam.floor_point_robot({160.0, 120.0});
  const auto top = cam.floor_point_robot({160.0, 0.0});
  REQUIRE(bottom);
  REQUIRE(middle);
  REQUIRE(top);
  CHECK(bottom->x() - s.offset_m == Approx(b).epsilon(1e-9));
  CHECK(middle->x() - s.offset_m == Approx(s.axis_distance_m).epsilon(1e-12));
  CHECK(top->x() - s.offset_m == Approx(t).epsilon(1e-9));
  // Widths (Eq 4.5-4.10): the thesis' w = 2 o tan(beta/2), o = slant distance, is exact on the
  // optical axis (w_d) only. For a pinhole the half-width at a row is its depth along the
  // axis times tan(beta/2), and the bottom row's depth is o_b cos(lambda/2): the thesis'
  // w_b = 38.85 cm (Table 4.2) is the rounder cone model; the exact pinhole gives 37.77 cm.
  const auto left_b = cam.floor_point_robot({0.0, 240.0});
  const auto right_b = cam.floor_point_robot({320.0, 240.0});
  const double w_b = left_b->y() - right_b->y();
  const double o_b = std::hypot(s.height_m, b);
  CHECK(2 * o_b * std::tan(s.hfov_rad / 2) == Approx(0.3885).margin(0.0005));  // Table 4.2, the thesis formula
  CHECK(w_b == Approx(2 * o_b * std::cos(s.vfov_rad / 2) * std::tan(s.hfov_rad / 2)).epsilon(1e-9));
  const auto left_d = cam.floor_point_robot({0.0, 120.0});
  CHECK(2 * left_d->y() == Approx(0.6702).margin(0.0005));
}

TEST_CASE("projection and back-projection are inverse, and the horizon has no floor", "[core][camera]") {
  const mvnav::CameraModel cam(mvnav::CameraSetup{});
  for (double u : {0.5, 100.25, 319.5})
    for (double v : {239.5, 150.0, 40.0}) {
      const auto p = cam.floor_point_robot({u, v});
      REQUIRE(p);
      const auto px = cam.project_robot({p->x(), p->y(), 0.0});
      REQUIRE(px);
      CHECK(px->x() == Approx(u).margin(1e-9));
      CHECK(px->y() == Approx(v).margin(1e-9));
    }
  CHECK_FALSE(cam.floor_point_robot({160.0, cam.horizon_v_px() - 1.0}));
  CHECK_FALSE(cam.project_robot({-1.0, 0.0, 0.0}));  // behind the camera
  // A point left of the robot appears left in the image.
  const auto left = cam.project_robot({1.34, 0.2, 0.0});
  CHECK(left->x() < 160.0);
}

TEST_CASE("camera setup validation names the field", "[core][camera]") {
  mvnav::CameraSetup s;
  s.height_m = -0.3;
  CHECK_THROWS_WITH(s.validate(), Catch::Contains("height"));
  s = {};
  s.hfov_rad = 0.0;
  CHECK_THROWS_WITH(s.validate(), Catch::Contains("horizontal view angle"));
  s = {};
  s.width_px = 0;
  CHECK_THROWS_AS(s.validate(), mvnav::ConfigError);
  s = {};
  s.axis_distance_m = -0.05;
  CHECK_THROWS_WITH(s.validate(), Catch::Contains("axis distance"));
  s = {};
  s.yaw_rad = deg_to_rad(50.0);
  CHECK_THROWS_WITH(s.validate(), Catch::Contains("mount yaw"));
  s = {};
  s.roll_rad = -deg_to_rad(50.0);
  CHECK_THROWS_WITH(s.validate(), Catch::Contains("roll"));
  s = {};
  s.lateral_offset_m = std::nan("");
  CHECK_THROWS_WITH(s.validate(), Catch::Contains("lateral offset"));
}

TEST_CASE("a camera looking steeply or straight down is a valid setup, the thesis method refuses it",
          "[core][camera]") {
  mvnav::CameraSetup s;
  s.axis_distance_m = 0.05;  // the bottom row sees the floor behind the camera's foot point
  CHECK_NOTHROW(s.validate());
  CHECK_THROWS_WITH(mvnav::VOdometryEstimator(s), Catch::Contains("behind the camera"));
  CHECK_THROWS_WITH(mvnav::PrecipiceDetector(s), Catch::Contains("behind the camera"));
  s.set_pitch_rad(deg_to_rad(90.0));
  CHECK(s.axis_distance_m == 0.0);
  CHECK(s.pitch_rad() == Approx(std::numbers::pi / 2));
  const mvnav::CameraModel cam(s);
  // Straight down: the image centre sees the foot point, the top of the image looks ahead.
  const auto centre = cam.floor_point_robot({160.0, 120.0});
  REQUIRE(centre);
  CHECK(centre->x() == Approx(s.offset_m).margin(1e-12));
  CHECK(centre->y() == Approx(0.0).margin(1e-12));
  const auto top = cam.floor_point_robot({160.0, 0.0});
  REQUIRE(top);
  CHECK(top->x() - s.offset_m == Approx(s.height_m * 120.0 / cam.fy_px()).epsilon(1e-12));
  CHECK_NOTHROW(mvnav::PlanarOdometry(s));
  CHECK_THROWS_WITH(s.set_pitch_rad(deg_to_rad(95.0)), Catch::Contains("pitch"));
}
