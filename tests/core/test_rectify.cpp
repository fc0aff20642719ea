// Calibrated lenses and imperfect mounts: the distortion models against their formulas, and
// exact fields of a real camera recovered through FieldRectifier.
#include "catch.hpp"
#include "synthetic_field.hpp"

#include "mvnav/camera.hpp"
#include "mvnav/error.hpp"
#include "mvnav/geometry.hpp"
#include "mvnav/planar.hpp"
#include "mvnav/rectify.hpp"
#include "mvnav/vodometry.hpp"

#include <cmath>
#include <string>
#include <vector>

using mvnav::CameraIntrinsics;
using mvnav::CameraModel;
using mvnav::CameraSetup;
using mvnav::deg_to_rad;
using mvnav::DistortionModel;

namespace {

CameraIntrinsics lens(double hfov_deg, DistortionModel model, std::array<double, 5> k, double dcx = 0.0,
                      double dcy = 0.0) {
  CameraIntrinsics in;
  in.fx_px = 160.0 / std::tan(deg_to_rad(hfov_deg / 2));
  in.fy_px = in.fx_px * 1.002;  // slightly non-square pixels
  in.cx_px = 160.0 + dcx;
  in.cy_px = 120.0 + dcy;
  in.model = model;
  in.coeffs = k;
  return in;
}

struct NamedSetup {
  std::string name;
  CameraSetup setup;
};

/// Real cameras of the issue: wide lenses off-centre, a fisheye, a misaligned mount, a nadir camera.
std::vector<NamedSetup> real_setups() {
  std::vector<NamedSetup> out;
  CameraSetup s;
  s.set_pitch_rad(deg_to_rad(30.0));
  s.intrinsics = lens(60.0, DistortionModel::kPlumbBob, {-0.2, 0.05, 0.001, -0.0005, 0.0}, 3.2, -2.1);
  out.push_back({"60 deg plumb_bob, off-centre", s});
  s.intrinsics = lens(75.0, DistortionModel::kPlumbBob, {-0.3, 0.08, 0.0, 0.0, 0.0}, -4.0, 3.0);
  s.set_pitch_rad(deg_to_rad(38.0));
  out.push_back({"75 deg plumb_bob", s});
  s.intrinsics = lens(90.0, DistortionModel::kEquidistant, {0.05, -0.01, 0.002, -0.0003, 0.0}, 1.5, 0.5);
  s.set_pitch_rad(deg_to_rad(45.0));
  out.push_back({"90 deg equidistant", s});
  CameraSetup m;  // the thesis lens, mounted 2 deg yawed, 1.5 deg rolled, 3 cm left, 2 cm higher
  m.height_m = 0.33;
  m.yaw_rad = deg_to_rad(2.0);
  m.roll_rad = deg_to_rad(1.5);
  m.lateral_offset_m = 0.03;
  out.push_back({"misaligned mount", m});
  m.intrinsics = lens(60.0, DistortionModel::kPlumbBob, {-0.2, 0.05, 0.0, 0.0, 0.0}, 2.0, 2.0);
  m.set_pitch_rad(deg_to_rad(32.0));
  m.yaw_rad = deg_to_rad(-3.0);
  m.roll_rad = deg_to_rad(-2.0);
  m.lateral_offset_m = -0.025;
  out.push_back({"wide lens and misaligned mount", m});
  CameraSetup n;  // optical-flow-sensor style: straight down, 12 cm above the floor
  n.height_m = 0.12;
  n.set_pitch_rad(deg_to_rad(90.0));
  n.hfov_rad = deg_to_rad(60.0);
  n.vfov_rad = deg_to_rad(46.8);
  n.offset_m = 0.1;
  out.push_back({"nadir", n});
  return out;
}

}  // namespace

TEST_CASE("rectify: plumb_bob and equidistant distortion match their formulas", "[core][rectify]") {
  CameraSetup s;
  CameraIntrinsics k;
  k.fx_px = 300.0;
  k.fy_px = 310.0;
  k.cx_px = 160.5;
  k.cy_px = 120.5;
  k.model = DistortionModel::kPlumbBob;
  k.coeffs = {-0.2, 0.05, 0.001, -0.0005, 0.01};
  s.intrinsics = k;
  const CameraModel pb(s);
  REQUIRE(pb.distorts());
  // Evaluated by hand from OpenCV's radial-tangential formula.
  const Eigen::Vector2d px = pb.distort({0.1, -0.2});
  CHECK(px.x() == Approx(190.1812875).epsilon(1e-12));
  CHECK(px.y() == Approx(59.1586725).epsilon(1e-12));
  k.model = DistortionModel::kEquidistant;
  k.coeffs = {0.1, -0.02, 0.003, -0.0004, 0.0};
  s.intrinsics = k;
  const CameraModel fe(s);
  // theta = atan(0.5), theta_d = theta (1 + k1 theta^2 + ... + k4 theta^8), scaled by theta_d / r.
  const Eigen::Vector2d pf = fe.distort({0.3, 0.4});
  CHECK(pf.x() == Approx(245.67591051057906).epsilon(1e-12));
  CHECK(pf.y() == Approx(237.8534767034645).epsilon(1e-12));
}

TEST_CASE("rectify: undistortion inverts the distortion over the whole frame", "[core][rectify]") {
  for (const auto& [name, s] : real_setups()) {
    CAPTURE(name);
    const CameraModel cam(s);
    double worst = 0.0;
    for (double v = 0.0; v <= 240.0; v += 7.5)
      for (double u = 0.0; u <= 320.0; u += 7.5) {
        const auto n = cam.undistort({u, v});
        REQUIRE(n);
        worst = std::max(worst, (cam.distort(*n) - Eigen::Vector2d(u, v)).norm());
      }
    CHECK(worst < 1e-9);
  }
}

TEST_CASE("rectify: floor points round-trip through any mount and lens", "[core][rectify]") {
  for (const auto& [name, s] : real_setups()) {
    CAPTURE(name);
    const CameraModel cam(s);
    int seen = 0;
    for (double v = 100.5; v < 240.0; v += 20.0)
      for (double u = 0.5; u < 320.0; u += 20.0) {
        const auto p = cam.floor_point_robot({u, v});
        if (!p) continue;
        ++seen;
        const auto back = cam.project_robot({p->x(), p->y(), 0.0});
        REQUIRE(back);
        CHECK(back->x() == Approx(u).margin(1e-9));
        CHECK(back->y() == Approx(v).margin(1e-9));
      }
    CHECK(seen > 50);
  }
  // The mount moves the camera: 3 cm left, yawed left, it sees the floor point ahead of its
  // own foot point on its optical axis, rotated by the yaw.
  CameraSetup m;
  m.lateral_offset_m = 0.03;
  m.yaw_rad = deg_to_rad(10.0);
  const CameraModel cam(m);
  const auto axis = cam.floor_point_robot(cam.principal_point_px());
  REQUIRE(axis);
  CHECK(axis->x() == Approx(m.offset_m + m.axis_distance_m * std::cos(m.yaw_rad)).epsilon(1e-12));
  CHECK(axis->y() == Approx(m.lateral_offset_m + m.axis_distance_m * std::sin(m.yaw_rad)).epsilon(1e-12));
  // Rolled right side down: the right half of the image looks nearer.
  CameraSetup r;
  r.roll_rad = deg_to_rad(3.0);
  const CameraModel rolled(r);
  CHECK(rolled.floor_point_robot({300.0, 120.0})->x() < rolled.floor_point_robot({20.0, 120.0})->x());
}

TEST_CASE("rectify: exact fields of real cameras are recovered to 1e-6 by the planar odometry", "[core][rectify]") {
  struct Motion {
    double dx, dy, dpsi;
  };
  const std::vector<Motion> motions = {{0.02, 0.0, 0.0},  {-0.015, 0.0, 0.0},           {0.0, 0.0, deg_to_rad(2.5)},
                                       {0.0, 0.0, deg_to_rad(-4.0)}, {0.012, 0.0, deg_to_rad(1.2)}};
  for (const auto& [name, s] : real_setups()) {
    CAPTURE(name);
    const CameraModel real(s);
    mvnav::PlanarParams free;
    free.nonholonomic_sigma_m = 0.0;  // nothing pulls the lateral step to the arc's
    mvnav::PlanarOdometry odo(s, free);
    for (const Motion& m : motions) {
      CAPTURE(m.dx, m.dpsi);
      // An arc's chord: the lateral step of a constant (v, w).
      const double dy = m.dpsi != 0.0 ? m.dx / m.dpsi * (1.0 - std::cos(m.dpsi)) : 0.0;
      const double dx = m.dpsi != 0.0 ? m.dx / m.dpsi * std::sin(m.dpsi) : m.dx;
      const mvnav::MotionField f = mvnav::testing::exact_field(real, dx, dy, m.dpsi, 65535);
      const mvnav::PlanarStep st = odo.measure(f);
      REQUIRE(st.status == mvnav::PlanarStatus::kOk);
      CHECK(st.used >= 60);
      CHECK(st.forward_m == Approx(dx).margin(1e-6));
      CHECK(st.lateral_m == Approx(dy).margin(1e-6));
      CHECK(st.yaw_rad == Approx(m.dpsi).margin(1e-6));
    }
  }
}

TEST_CASE("rectify: without the lens model the same fields read wrong", "[core][rectify]") {
  // The reason for all of the above: a 75 deg lens read as a pinhole of its view angle.
  const NamedSetup wide = real_setups()[1];
  const CameraModel real(wide.setup);
  const mvnav::MotionField f = mvnav::testing::exact_field(real, 0.02, 0.0, 0.0, 65535);
  mvnav::PlanarOdometry naive(wide.setup.ideal());
  const mvnav::PlanarStep st = naive.measure(f);
  REQUIRE(st.status == mvnav::PlanarStatus::kOk);
  CHECK(std::abs(st.forward_m - 0.02) > 2e-4);  // > 1 %
}

TEST_CASE("rectify: an ideal camera passes through, a real one needs the rectifier", "[core][rectify]") {
  const CameraSetup ideal;
  mvnav::FieldRectifier id(ideal);
  CHECK(id.is_identity());
  const mvnav::MotionField f = mvnav::testing::exact_field(CameraModel(ideal), 0.02, 0.0, 0.0, 4);
  CHECK(&id.apply(f) == &f);
  const CameraSetup real = real_setups()[0].setup;
  CHECK_FALSE(real.is_ideal());
  CHECK(real.ideal().is_ideal());
  CHECK_THROWS_WITH(mvnav::LookupTable(real), Catch::Contains("FieldRectifier"));
  mvnav::FieldRectifier r(real);
  CHECK_FALSE(r.is_identity());
  // Each rectified vector's measured point and reference are the ideal camera's pixels of the
  // floor points the real one saw.
  const CameraModel real_cam(real);
  const mvnav::MotionField rf = mvnav::testing::exact_field(real_cam, 0.02, 0.0, deg_to_rad(1.0), 65535);
  const mvnav::MotionField& out = r.apply(rf);
  REQUIRE(out.size() > 50);
  REQUIRE(out.has_centroids());
  const CameraModel ideal_cam(real.ideal());
  for (std::size_t i = 0; i < rf.size(); i += 17) {
    const mvnav::BlockVector& in = rf.vectors()[i];
    const auto floor_now = real_cam.floor_point_robot(in.center_px());
    const auto floor_then = real_cam.floor_point_robot(in.reference_px());
    REQUIRE(floor_now);
    REQUIRE(floor_then);
    const Eigen::Vector2d now = *ideal_cam.project_robot({floor_now->x(), floor_now->y(), 0.0});
    const Eigen::Vector2d then = *ideal_cam.project_robot({floor_then->x(), floor_then->y(), 0.0});
    // Vectors without a floor point are dropped, so match by position.
    bool found = false;
    for (std::size_t j = 0; j < out.size() && !found; ++j) {
      const Eigen::Vector2d c = out.vectors()[j].center_px() +
                                Eigen::Vector2d(out.centroids()[j].dx_px, out.centroids()[j].dy_px);
      if ((c - now).norm() > 1e-4) continue;
      found = true;
      CHECK((c + out.vectors()[j].motion_px() - then).norm() < 1e-4);
    }
    CHECK(found);
  }
}

TEST_CASE("rectify: lens models that cannot be inverted over the frame are refused", "[core][rectify]") {
  CameraSetup s;
  s.intrinsics = lens(90.0, DistortionModel::kPlumbBob, {-0.9, 0.0, 0.0, 0.0, 0.0});
  CHECK_THROWS_WITH(s.validate(), Catch::Contains("cannot be inverted"));
  s.intrinsics = lens(60.0, DistortionModel::kPlumbBob, {-0.2, 0.0, 0.0, 0.0, 0.0});
  s.intrinsics->fx_px = -1.0;
  CHECK_THROWS_WITH(s.validate(), Catch::Contains("focal"));
  s.intrinsics = lens(60.0, DistortionModel::kEquidistant, {0.0, 0.0, 0.0, 0.0, 0.1});
  CHECK_THROWS_WITH(s.validate(), Catch::Contains("four coefficients"));
}

TEST_CASE("rectify: the thesis method on a rectified wide-lens field reads the step", "[core][rectify]") {
  // The thesis' classifier and lookup table run in the ideal camera too (approximate by design:
  // one motion per frame, block centres).
  const NamedSetup wide = real_setups()[0];
  mvnav::VOdometryEstimator vo(wide.setup);
  const CameraModel real(wide.setup);
  const mvnav::OdometryStep st = vo.estimate(mvnav::testing::exact_field(real, 0.02, 0.0, 0.0, 65535));
  REQUIRE(st.status == mvnav::StepStatus::kOk);
  CHECK(st.motion == mvnav::MotionClass::kForward);
  CHECK(st.forward_m == Approx(0.02).epsilon(0.02));
}
