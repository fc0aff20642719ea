// Derived geometry (Eq 4.1-4.11, Table 4.2) and the lookup tables of Eq 5.1.
#include "catch.hpp"

#include "mvnav/camera.hpp"
#include "mvnav/error.hpp"
#include "mvnav/geometry.hpp"

#include <cmath>
#include <numbers>

using mvnav::deg_to_rad;
using mvnav::rad_to_deg;

TEST_CASE("geometry: the formulas of Eq 4.1-4.11 hold exactly", "[core][geometry]") {
  const mvnav::CameraSetup s{};
  const auto g = mvnav::derive_geometry(s);
  const double h = s.height_m;
  const double d = s.axis_distance_m;
  const double theta = std::atan(d / h);
  CHECK(g.tilt_rad == theta);
  CHECK(g.depression_rad == Approx(std::numbers::pi / 2 - theta).epsilon(1e-15));
  CHECK(g.bottom_distance_m == h * std::tan(theta - s.vfov_rad / 2));
  CHECK(g.top_distance_m == h * std::tan(theta + s.vfov_rad / 2));
  CHECK(g.slant_bottom_m == std::sqrt(h * h + g.bottom_distance_m * g.bottom_distance_m));
  CHECK(g.slant_bottom_m == Approx(g.bottom_distance_m / std::sin(theta - s.vfov_rad / 2)).epsilon(1e-14));
  CHECK(g.slant_axis_m == Approx(d / std::sin(theta)).epsilon(1e-14));
  CHECK(g.slant_top_m == Approx(g.top_distance_m / std::sin(theta + s.vfov_rad / 2)).epsilon(1e-14));
  const double tb = std::tan(s.hfov_rad / 2);
  CHECK(g.width_bottom_m == 2 * g.slant_bottom_m * tb);
  CHECK(g.width_axis_m == 2 * g.slant_axis_m * tb);
  CHECK(g.width_top_m == 2 * g.slant_top_m * tb);
  CHECK(g.focal_px == Approx(160.0 / tb).epsilon(1e-15));
  CHECK(g.focal_y_px == Approx(120.0 / std::tan(s.vfov_rad / 2)).epsilon(1e-15));
  CHECK(g.vanishing_y_px == Approx(g.focal_y_px * h / d).epsilon(1e-14));  // Eq 4.11
  CHECK(g.horizon_v_px == Approx(120.0 - g.vanishing_y_px).epsilon(1e-15));
  CHECK(g.center_u_px == 160.0);
  CHECK(g.center_v_px == 120.0);
  CHECK(g.offset_m == s.offset_m);
}

TEST_CASE("geometry: Table 4.2 within its rounding", "[core][geometry]") {
  const auto g = mvnav::derive_geometry(mvnav::CameraSetup{});
  CHECK(rad_to_deg(g.tilt_rad) == Approx(72.78).margin(0.005));
  // Exact values from the formulas: b = 52.16 cm, t = 476.35 cm, w_t = 305.61 cm; the table
  // rounds its intermediate angles, so t and w_t are 0.1 % off.
  CHECK(g.bottom_distance_m == Approx(0.5217).margin(0.0002));
  CHECK(g.bottom_distance_m == Approx(0.5216).margin(0.00005));
  CHECK(g.top_distance_m == Approx(4.7679).margin(0.005));
  CHECK(g.top_distance_m == Approx(4.7635).margin(0.00005));
  CHECK(g.width_bottom_m == Approx(0.3885).margin(0.0005));
  CHECK(g.width_axis_m == Approx(0.6702).margin(0.0005));
  CHECK(g.width_top_m == Approx(3.0589).margin(0.003));
  CHECK(g.width_top_m == Approx(3.0561).margin(0.00005));
  CHECK(g.vanishing_y_px == Approx(155.0).margin(0.5));
  // Thesis: "v_y is located about 35 pixels above the top line of the screen".
  CHECK(g.horizon_v_px == Approx(-35.0).margin(0.5));
  // "Focal length 50" at 1 mm : 1 px is F = 500 px.
  CHECK(g.focal_px == Approx(500.0).margin(1.0));
}

TEST_CASE("geometry: the exact pinhole widths of the bottom and top rows", "[core][geometry]") {
  const mvnav::CameraSetup s{};
  const auto g = mvnav::derive_geometry(s);
  const mvnav::CameraModel cam(s);
  // The thesis' cone model w = 2 o tan(beta/2) is exact on the optical axis only; at the
  // image's bottom edge the pinhole width is o_b cos(lambda/2) 2 tan(beta/2).
  const double w_b = cam.floor_point_robot({0.0, 240.0})->y() - cam.floor_point_robot({320.0, 240.0})->y();
  const double w_d = cam.floor_point_robot({0.0, 120.0})->y() - cam.floor_point_robot({320.0, 120.0})->y();
  const double w_t = cam.floor_point_robot({0.0, 0.0})->y() - cam.floor_point_robot({320.0, 0.0})->y();
  CHECK(g.exact_width_bottom_m == Approx(g.slant_bottom_m * std::cos(s.vfov_rad / 2) * 2 * std::tan(s.hfov_rad / 2))
                                      .epsilon(1e-14));
  CHECK(w_b == Approx(g.exact_width_bottom_m).epsilon(1e-9));
  CHECK(w_d == Approx(g.width_axis_m).epsilon(1e-9));
  CHECK(w_t == Approx(g.exact_width_top_m).epsilon(1e-9));
  CHECK(g.exact_width_bottom_m == Approx(0.3777).margin(0.0001));
}

TEST_CASE("geometry: an invalid setup is refused", "[core][geometry]") {
  mvnav::CameraSetup s;
  s.height_m = 0.0;
  CHECK_THROWS_AS(mvnav::derive_geometry(s), mvnav::ConfigError);
  CHECK_THROWS_AS(mvnav::LookupTable(s), mvnav::ConfigError);
}

TEST_CASE("lut: rows agree with CameraModel::floor_point_robot at the centre column", "[core][geometry][lut]") {
  const mvnav::CameraSetup s{};
  const mvnav::CameraModel cam(s);
  const mvnav::LookupTable lut(s);
  int checked = 0;
  for (int k = 0; k <= 240 * 4; ++k) {
    const double v = k / 4.0;
    const auto y = lut.distance_m(v);
    const auto p = cam.floor_point_robot({160.0, v});
    REQUIRE(y);
    REQUIRE(p);
    CHECK(*y == Approx(p->x() - s.offset_m).margin(1e-9));
    CHECK(std::abs(p->y()) < 1e-12);
    ++checked;
  }
  CHECK(checked == 961);
  // Eq 5.1 in the thesis' coordinates: Y = h tan(theta + atan(y/F)), y = H/2 - v up.
  const auto g = lut.geometry();
  CHECK(*lut.distance_m(240.0) == Approx(g.bottom_distance_m).epsilon(1e-12));
  CHECK(*lut.distance_m(120.0) == Approx(s.axis_distance_m).epsilon(1e-12));
  CHECK(*lut.distance_m(0.0) == Approx(g.top_distance_m).epsilon(1e-12));
  // Distance grows monotonically toward the horizon.
  CHECK(*lut.distance_m(100.25) > *lut.distance_m(100.5));
}

TEST_CASE("lut: floor points agree with the camera model everywhere in the frame", "[core][geometry][lut]") {
  const mvnav::CameraSetup s{};
  const mvnav::CameraModel cam(s);
  const mvnav::LookupTable lut(s);
  for (double u : {0.0, 8.0, 77.25, 160.0, 233.5, 312.0, 320.0, -20.75, 350.0})
    for (double v : {0.0, 8.0, 120.0, 136.0, 201.75, 232.0, 240.0, 250.5, -10.0, 170.1}) {
      const auto a = lut.floor_point_robot({u, v});
      const auto b = cam.floor_point_robot({u, v});
      REQUIRE(a);
      REQUIRE(b);
      CHECK(a->x() == Approx(b->x()).margin(1e-9));
      CHECK(a->y() == Approx(b->y()).margin(1e-9));
    }
}

TEST_CASE("lut: quarter-pel positions are table reads, others use the exact formula", "[core][geometry][lut]") {
  const mvnav::LookupTable lut(mvnav::CameraSetup{});
  using L = mvnav::LookupTable;
  REQUIRE(L::kSubPel == 4);
  const auto table = lut.distance_table_m();
  REQUIRE(table.size() == static_cast<std::size_t>((240 + 2 * L::kMarginPx) * 4 + 1));
  CHECK(lut.v_min_px() == -L::kMarginPx);
  // Entry k is the value at v = v_min + k/4, read back bit for bit.
  for (const double v : {0.0, 0.25, 119.5, 136.75, 239.75, 240.0, 300.0, -30.0}) {
    const auto k = static_cast<std::size_t>((v - lut.v_min_px()) * 4);
    REQUIRE(lut.distance_m(v));
    CHECK(*lut.distance_m(v) == table[k]);
    CHECK(table[k] == *lut.distance_formula_m(v));
  }
  // Eighth-pel and odd positions: exact formula.
  for (const double v : {100.125, 170.1, 239.9}) CHECK(*lut.distance_m(v) == *lut.distance_formula_m(v));
  // Beyond the table's range (reference far below the frame): still exact.
  CHECK(*lut.distance_m(400.0) == *lut.distance_formula_m(400.0));
  CHECK(*lut.distance_m(400.0) < *lut.distance_m(240.0));
  // Lateral scale: depth along the optical axis over fx.
  const mvnav::CameraModel cam(mvnav::CameraSetup{});
  const auto p = cam.floor_point_robot({300.0, 200.0});
  CHECK(*lut.lateral_m_per_px(200.0) == Approx(-p->y() / (300.0 - 160.0)).epsilon(1e-12));
  CHECK(*lut.lateral_m_per_px(200.0) == lut.lateral_table_m()[static_cast<std::size_t>((200.0 + 64) * 4)]);
}

TEST_CASE("lut: rows at and above the horizon are invalid, never infinite", "[core][geometry][lut]") {
  {
    const mvnav::LookupTable lut(mvnav::CameraSetup{});
    const double horizon = lut.geometry().horizon_v_px;  // about -35 px
    CHECK_FALSE(lut.row_sees_floor(horizon));
    CHECK_FALSE(lut.distance_m(horizon));
    CHECK_FALSE(lut.distance_m(-40.0));   // table entry, marked NaN
    CHECK_FALSE(lut.distance_m(-64.0));   // first table entry
    CHECK_FALSE(lut.distance_m(-500.0));  // formula
    CHECK_FALSE(lut.lateral_m_per_px(-40.0));
    CHECK_FALSE(lut.floor_point_robot({160.0, -40.0}));
    CHECK(lut.distance_m(-30.0));
    CHECK(std::isnan(lut.distance_table_m()[0]));
    for (const double x : lut.distance_table_m()) CHECK_FALSE(std::isinf(x));
  }
  {
    // A camera looking far ahead: the horizon lies inside the frame.
    mvnav::CameraSetup s;
    s.axis_distance_m = 3.0;
    const mvnav::LookupTable lut(s);
    const auto g = lut.geometry();
    REQUIRE(g.horizon_v_px > 0.0);
    REQUIRE(g.horizon_v_px < 240.0);
    CHECK(std::isinf(g.top_distance_m));
    const double k_horizon = std::floor(g.horizon_v_px * 4) / 4;  // last quarter-pel row at or above it
    CHECK_FALSE(lut.distance_m(k_horizon));
    CHECK_FALSE(lut.distance_m(0.0));
    REQUIRE(lut.distance_m(k_horizon + 0.25));
    CHECK(std::isfinite(*lut.distance_m(k_horizon + 0.25)));
    CHECK(*lut.distance_m(k_horizon + 0.25) > 20.0);
    for (const double x : lut.distance_table_m()) CHECK_FALSE(std::isinf(x));
    for (const double x : lut.lateral_table_m()) CHECK_FALSE(std::isinf(x));
  }
}

TEST_CASE("lut: column bearings", "[core][geometry][lut]") {
  const mvnav::CameraSetup s{};
  const mvnav::LookupTable lut(s);
  CHECK(lut.column_bearing_rad(160.0) == 0.0);
  CHECK(lut.column_bearing_rad(0.0) == Approx(s.hfov_rad / 2).epsilon(1e-14));   // left edge: +beta/2
  CHECK(lut.column_bearing_rad(320.0) == Approx(-s.hfov_rad / 2).epsilon(1e-14));
  CHECK(lut.column_bearing_rad(100.25) == -lut.column_bearing_rad(219.75));
  CHECK(lut.column_bearing_rad(100.25) == lut.bearing_formula_rad(100.25));
  CHECK(lut.column_bearing_rad(100.1) == lut.bearing_formula_rad(100.1));
  // The thesis' linear 35.5 deg / 320 px = 0.1109375 deg/px is the mean slope over the frame.
  CHECK(rad_to_deg(lut.column_bearing_rad(0.0) - lut.column_bearing_rad(320.0)) / 320.0 ==
        Approx(0.1109375).epsilon(1e-12));
  const mvnav::CameraModel cam(s);
  CHECK(lut.column_bearing_rad(161.0) == Approx(-std::atan(1.0 / cam.fx_px())).epsilon(1e-14));
}
