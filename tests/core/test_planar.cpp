// Planar egomotion (robust 2-D rigid fit of floor-projected vectors) on synthetic fields
// built from the exact camera model.
#include "catch.hpp"
#include "synthetic_field.hpp"

#include "mvnav/camera.hpp"
#include "mvnav/error.hpp"
#include "mvnav/geometry.hpp"
#include "mvnav/motion_field.hpp"
#include "mvnav/planar.hpp"
#include "mvnav/pose2.hpp"

#include <Eigen/LU>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <utility>
#include <vector>

using mvnav::deg_to_rad;
using mvnav::MotionClass;
using mvnav::PlanarStatus;

namespace {

// Tolerances, from the worst cases measured (printed by the tests) with some headroom, for
// the default model (the nonholonomic prior; the steps are constant (v, w) arcs):
// quarter-pel rounding alone: 0.236 mm and 0.0040 deg over 100 steps;
// 30 % random outliers (+-16 px), 50 fields: 0.149 mm and 0.0026 deg;
// 40 % coherent outliers (a 12 px offset), 50 fields: 0.173 mm and 0.0031 deg.
// (The free 3-DOF model, before the prior: 0.343 mm / 0.018 deg, 0.19 mm / 0.011 deg and
// 0.25 mm / 0.013 deg: a yaw and a lateral shift look alike from 1 m.)
constexpr double TOL_T_QPEL = 0.0003;                  // m
constexpr double TOL_YAW_QPEL = 0.006 * 3.14159265358979 / 180.0;  // rad
constexpr double TOL_T_OUTLIER = 0.00025;              // m
constexpr double TOL_YAW_OUTLIER = 0.005 * 3.14159265358979 / 180.0;  // rad

/// The field of a robot motion T_prev_cur = Pose2{dx, dy, dpsi} at motion_scale `scale`
/// (tests/support/synthetic_field.hpp; 65535 makes the rounding negligible).
mvnav::MotionField make_field(const mvnav::CameraModel& cam, double dx_m, double dy_m, double dpsi_rad,
                              std::uint16_t scale, mvnav::PictureType type = mvnav::PictureType::kP) {
  return mvnav::testing::exact_field(cam, dx_m, dy_m, dpsi_rad, scale, type);
}

/// Replaces `share` of the vectors with v >= 0.4 H by uniform random vectors up to +-max_px.
mvnav::MotionField with_outliers(mvnav::MotionField f, double share, double max_px, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<std::size_t> area;
  for (std::size_t i = 0; i < f.size(); ++i)
    if (f.vectors()[i].dst_y >= 0.4 * f.height_px()) area.push_back(i);
  std::shuffle(area.begin(), area.end(), rng);
  const auto n = static_cast<std::size_t>(std::lround(share * static_cast<double>(area.size())));
  for (std::size_t k = 0; k < n; ++k) {
    auto& v = f.mutable_vectors()[area[k]];
    const double sc = v.motion_scale;
    std::uniform_int_distribution<int> q(-static_cast<int>(max_px * sc), static_cast<int>(max_px * sc));
    v.motion_x = q(rng);
    v.motion_y = q(rng);
  }
  return f;
}

/// Adds a coherent offset (off_x, off_y px) to `share` of the vectors with v >= 0.4 H: a
/// block matched one texture period off, the same wrong way everywhere.
mvnav::MotionField with_offset_outliers(mvnav::MotionField f, double share, double off_x, double off_y,
                                        unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<std::size_t> area;
  for (std::size_t i = 0; i < f.size(); ++i)
    if (f.vectors()[i].dst_y >= 0.4 * f.height_px()) area.push_back(i);
  std::shuffle(area.begin(), area.end(), rng);
  const auto n = static_cast<std::size_t>(std::lround(share * static_cast<double>(area.size())));
  for (std::size_t k = 0; k < n; ++k) {
    auto& v = f.mutable_vectors()[area[k]];
    v.motion_x += static_cast<std::int32_t>(std::lround(off_x * v.motion_scale));
    v.motion_y += static_cast<std::int32_t>(std::lround(off_y * v.motion_scale));
  }
  return f;
}

/// Keeps every k-th vector.
mvnav::MotionField every_kth(const mvnav::MotionField& f, std::size_t k) {
  mvnav::MotionField out = f;
  out.mutable_vectors().clear();
  for (std::size_t i = 0; i < f.size(); i += k) out.add(f.vectors()[i]);
  return out;
}

struct Motion {
  double dx, dy, dpsi;
};

/// The step of a robot that drives the constant (v, w) arc for one frame: it turns by
/// dpsi = w dt and its rotation centre moves along the chord, at half the turn, by
/// 2 (v/w) sin(dpsi/2) (v dt when w = 0). `travel_m` = v dt.
Motion arc(double travel_m, double dpsi_rad) {
  const double chord = std::abs(dpsi_rad) < 1e-12 ? travel_m : 2.0 * travel_m / dpsi_rad * std::sin(dpsi_rad / 2.0);
  return {chord * std::cos(dpsi_rad / 2.0), chord * std::sin(dpsi_rad / 2.0), dpsi_rad};
}

/// Constant (v, w) steps: what the default (nonholonomic) model describes exactly.
const std::vector<Motion>& motions() {
  static const std::vector<Motion> m = {
      arc(0.02, 0.0),
      arc(-0.02, 0.0),
      arc(0.05, 0.0),
      arc(0.0, deg_to_rad(2.0)),
      arc(0.0, deg_to_rad(-2.0)),
      arc(0.03, deg_to_rad(1.5)),    // arc left
      arc(0.03, deg_to_rad(-1.5)),   // arc right
      arc(-0.02, deg_to_rad(1.0)),   // reversing arc
      arc(0.02, deg_to_rad(0.5)),
      arc(0.001, deg_to_rad(-0.3)),
  };
  return m;
}

/// Any rigid steps, lateral slips included: for the free 3-DOF model (nonholonomic_sigma_m = 0).
const std::vector<Motion>& rigid_motions() {
  static const std::vector<Motion> m = {
      {0.03, 0.0, deg_to_rad(1.5)},    // turns, then drives straight (not an arc)
      {0.02, 0.005, deg_to_rad(0.5)},  // with a lateral slip
      {0.001, -0.003, deg_to_rad(-0.3)},
      {0.0, 0.01, 0.0},                // pure sideways
  };
  return m;
}

/// The free 3-DOF model.
mvnav::PlanarParams free_params() {
  mvnav::PlanarParams p;
  p.nonholonomic_sigma_m = 0.0;
  return p;
}

}  // namespace

TEST_CASE("planar: signs follow the robot frame", "[core][planar]") {
  const mvnav::CameraSetup s{};
  const mvnav::CameraModel cam(s);
  const mvnav::LookupTable lut(s);
  const auto fwd = mvnav::estimate_planar(make_field(cam, 0.03, 0.0, 0.0, 4), lut);
  REQUIRE(fwd.status == PlanarStatus::kOk);
  CHECK(fwd.forward_m > 0.025);
  CHECK(fwd.dominant == MotionClass::kForward);
  const auto bwd = mvnav::estimate_planar(make_field(cam, -0.03, 0.0, 0.0, 4), lut);
  CHECK(bwd.forward_m < -0.025);
  CHECK(bwd.dominant == MotionClass::kBackward);
  const auto left = mvnav::estimate_planar(make_field(cam, 0.0, 0.0, deg_to_rad(3.0), 4), lut);
  REQUIRE(left.status == PlanarStatus::kOk);
  CHECK(left.yaw_rad > deg_to_rad(2.5));
  CHECK(left.dominant == MotionClass::kLeft);
  const auto right = mvnav::estimate_planar(make_field(cam, 0.0, 0.0, deg_to_rad(-3.0), 4), lut);
  CHECK(right.yaw_rad < deg_to_rad(-2.5));
  CHECK(right.dominant == MotionClass::kRight);
  const auto stop = mvnav::estimate_planar(make_field(cam, 0.0, 0.0, 0.0, 4), lut);
  CHECK(stop.status == PlanarStatus::kOk);
  CHECK(stop.dominant == MotionClass::kStop);
  CHECK(stop.forward_m == 0.0);
  CHECK(stop.yaw_rad == 0.0);
}

TEST_CASE("planar: an exact field of a known (v, w) is recovered to 1e-6, arcs included", "[core][planar]") {
  const mvnav::CameraSetup s{};
  const mvnav::CameraModel cam(s);
  const mvnav::LookupTable lut(s);
  for (const auto& m : motions()) {
    CAPTURE(m.dx, m.dy, m.dpsi);
    const auto step = mvnav::estimate_planar(make_field(cam, m.dx, m.dy, m.dpsi, 65535), lut);
    REQUIRE(step.status == PlanarStatus::kOk);
    CHECK(step.used >= 100);
    CHECK(step.inliers == step.used);
    CHECK(step.forward_m == Approx(m.dx).margin(1e-6));
    CHECK(step.lateral_m == Approx(m.dy).margin(1e-6));
    CHECK(step.yaw_rad == Approx(m.dpsi).margin(1e-6));
  }
}

TEST_CASE("planar: vectors that measure the motion off their block centre are exact at their texture centroids",
          "[core][planar]") {
  // Each block's vector is the exact motion of the point centre + o (o: quarter-pel offsets up
  // to 3.75 px, mostly towards the far side, as texture_centroid.hpp measures on brick), and
  // the field carries o as the block's centroid.
  const mvnav::CameraSetup s{};
  const mvnav::CameraModel cam(s);
  const mvnav::LookupTable lut(s);
  const Motion m = arc(0.03, deg_to_rad(1.5));
  const mvnav::Pose2 T{m.dx, m.dy, m.dpsi};
  mvnav::MotionField f(s.width_px, s.height_px);
  f.reset(1, 0.1, mvnav::PictureType::kP, s.width_px, s.height_px);
  for (int r = 0; r < f.mb_rows(); ++r)
    for (int c = 0; c < f.mb_cols(); ++c) {
      const mvnav::BlockOffset o{static_cast<float>(((c * 7 + r) % 5 - 2) * 0.75), static_cast<float>(-((c + r * 3) % 6) * 0.75 + 0.5)};
      const Eigen::Vector2d dst(c * 16 + 8, r * 16 + 8), at = dst + Eigen::Vector2d(o.dx_px, o.dy_px);
      const auto p_cur = cam.floor_point_robot(at);
      if (!p_cur) continue;
      const Eigen::Vector2d p_prev = T.transform(*p_cur);
      const auto ref = cam.project_robot({p_prev.x(), p_prev.y(), 0.0});
      if (!ref) continue;
      mvnav::BlockVector v;
      v.source = -1;
      v.dst_x = static_cast<std::int16_t>(dst.x());
      v.dst_y = static_cast<std::int16_t>(dst.y());
      v.motion_scale = 65535;
      v.motion_x = static_cast<std::int32_t>(std::lround((ref->x() - at.x()) * 65535.0));
      v.motion_y = static_cast<std::int32_t>(std::lround((ref->y() - at.y()) * 65535.0));
      f.add(v);
      f.mutable_centroids().push_back(o);
    }
  REQUIRE(f.has_centroids());
  const auto with = mvnav::estimate_planar(f, lut);
  REQUIRE(with.status == PlanarStatus::kOk);
  CHECK(with.inliers == with.used);
  CHECK(with.forward_m == Approx(T.x_m).margin(1e-6));
  CHECK(with.lateral_m == Approx(T.y_m).margin(1e-6));
  CHECK(with.yaw_rad == Approx(T.yaw_rad).margin(1e-6));
  // The same vectors read at the block centres: the motion of points ~1.4 px further up, so
  // the step reads short (by ~1.3 % here).
  mvnav::PlanarParams off;
  off.use_texture_centroids = false;
  const auto centre = mvnav::estimate_planar(f, lut, off);
  REQUIRE(centre.status == PlanarStatus::kOk);
  CHECK(centre.forward_m < T.x_m * 0.995);
  mvnav::MotionField none = f;
  none.mutable_centroids().clear();
  CHECK(mvnav::estimate_planar(none, lut).forward_m == centre.forward_m);
}

TEST_CASE("planar: the free 3-DOF model recovers any rigid step to 1e-6, the default holds slips to its prior",
          "[core][planar]") {
  const mvnav::CameraSetup s{};
  const mvnav::CameraModel cam(s);
  const mvnav::LookupTable lut(s);
  for (const auto& m : rigid_motions()) {
    CAPTURE(m.dx, m.dy, m.dpsi);
    const auto f = make_field(cam, m.dx, m.dy, m.dpsi, 65535);
    const auto held = mvnav::estimate_planar(f, lut);
    REQUIRE(held.status == PlanarStatus::kOk);
    // The nonholonomic prior pulls the lateral step towards the arc's chord.
    const double chord_lateral = m.dx * std::tan(m.dpsi / 2.0);
    CHECK(std::abs(held.lateral_m - chord_lateral) < std::abs(m.dy - chord_lateral));
    const auto step = mvnav::estimate_planar(f, lut, free_params());
    REQUIRE(step.status == PlanarStatus::kOk);
    CHECK(step.used >= 100);
    CHECK(step.inliers == step.used);
    CHECK(step.forward_m == Approx(m.dx).margin(1e-6));
    CHECK(step.lateral_m == Approx(m.dy).margin(1e-6));
    CHECK(step.yaw_rad == Approx(m.dpsi).margin(1e-6));
  }
}

TEST_CASE("planar: quarter-pel fields are recovered within the rounding", "[core][planar]") {
  const mvnav::CameraSetup s{};
  const mvnav::CameraModel cam(s);
  const mvnav::LookupTable lut(s);
  double worst_t = 0.0;
  double worst_yaw = 0.0;
  std::vector<Motion> all = motions();
  for (int k = 1; k <= 30; ++k)  // 2 mm .. 6 cm forward, with and without a turn
    for (const double turn : {0.0, 0.5, -1.0}) all.push_back(arc(k * 0.002, deg_to_rad(turn * k * 0.1)));
  for (const auto& m : all) {
    CAPTURE(m.dx, m.dy, m.dpsi);
    const auto step = mvnav::estimate_planar(make_field(cam, m.dx, m.dy, m.dpsi, 4), lut);
    REQUIRE(step.status == PlanarStatus::kOk);
    worst_t = std::max({worst_t, std::abs(step.forward_m - m.dx), std::abs(step.lateral_m - m.dy)});
    worst_yaw = std::max(worst_yaw, std::abs(step.yaw_rad - m.dpsi));
  }
  std::printf("planar quarter-pel: worst translation error %.3f mm, worst yaw error %.4f deg over %zu steps\n",
              worst_t * 1e3, mvnav::rad_to_deg(worst_yaw), all.size());
  CHECK(worst_t < TOL_T_QPEL);
  CHECK(worst_yaw < TOL_YAW_QPEL);
}

TEST_CASE("planar: 30 % random outliers do not move the estimate", "[core][planar]") {
  const mvnav::CameraSetup s{};
  const mvnav::CameraModel cam(s);
  const mvnav::LookupTable lut(s);
  double worst_t = 0.0;
  double worst_yaw = 0.0;
  unsigned seed = 1;
  for (const auto& m : motions()) {
    for (int rep = 0; rep < 5; ++rep, ++seed) {
      CAPTURE(m.dx, m.dy, m.dpsi, seed);
      const auto f = with_outliers(make_field(cam, m.dx, m.dy, m.dpsi, 4), 0.3, 16.0, seed);
      const auto step = mvnav::estimate_planar(f, lut);
      REQUIRE(step.status == PlanarStatus::kOk);
      CHECK(step.inliers < step.used);
      worst_t = std::max({worst_t, std::abs(step.forward_m - m.dx), std::abs(step.lateral_m - m.dy)});
      worst_yaw = std::max(worst_yaw, std::abs(step.yaw_rad - m.dpsi));
    }
  }
  std::printf("planar 30%% outliers: worst translation error %.3f mm, worst yaw error %.4f deg\n", worst_t * 1e3,
              mvnav::rad_to_deg(worst_yaw));
  CHECK(worst_t < TOL_T_OUTLIER);
  CHECK(worst_yaw < TOL_YAW_OUTLIER);
}

TEST_CASE("planar: 40 % coherent outliers (a texture period off) do not capture the fit", "[core][planar]") {
  const mvnav::CameraSetup s{};
  const mvnav::CameraModel cam(s);
  const mvnav::LookupTable lut(s);
  double worst_t = 0.0;
  double worst_yaw = 0.0;
  unsigned seed = 100;
  for (const auto& m : motions()) {
    for (int rep = 0; rep < 5; ++rep, ++seed) {
      CAPTURE(m.dx, m.dy, m.dpsi, seed);
      const auto f = with_offset_outliers(make_field(cam, m.dx, m.dy, m.dpsi, 4), 0.4, 0.0, -12.0, seed);
      const auto step = mvnav::estimate_planar(f, lut);
      REQUIRE(step.status == PlanarStatus::kOk);
      worst_t = std::max({worst_t, std::abs(step.forward_m - m.dx), std::abs(step.lateral_m - m.dy)});
      worst_yaw = std::max(worst_yaw, std::abs(step.yaw_rad - m.dpsi));
    }
  }
  std::printf("planar 40%% coherent outliers: worst translation error %.3f mm, worst yaw error %.4f deg\n",
              worst_t * 1e3, mvnav::rad_to_deg(worst_yaw));
  CHECK(worst_t < TOL_T_OUTLIER);
  CHECK(worst_yaw < TOL_YAW_OUTLIER);
}

TEST_CASE("planar: the covariance grows as vectors are removed", "[core][planar]") {
  const mvnav::CameraSetup s{};
  const mvnav::CameraModel cam(s);
  const mvnav::LookupTable lut(s);
  for (const auto& m : motions()) {
    CAPTURE(m.dx, m.dy, m.dpsi);
    const auto f = make_field(cam, m.dx, m.dy, m.dpsi, 4);
    const auto a = mvnav::estimate_planar(f, lut);
    const auto b = mvnav::estimate_planar(every_kth(f, 2), lut);
    const auto c = mvnav::estimate_planar(every_kth(f, 4), lut);
    REQUIRE(a.status == PlanarStatus::kOk);
    REQUIRE(b.status == PlanarStatus::kOk);
    REQUIRE(c.status == PlanarStatus::kOk);
    CHECK(a.used > b.used);
    CHECK(b.used > c.used);
    // Symmetric positive definite.
    CHECK((a.covariance - a.covariance.transpose()).norm() < 1e-15);
    CHECK(a.covariance.determinant() > 0.0);
    CHECK(a.covariance.trace() < b.covariance.trace());
    CHECK(b.covariance.trace() < c.covariance.trace());
    for (int i = 0; i < 3; ++i) {
      CHECK(a.covariance(i, i) < b.covariance(i, i));
      CHECK(b.covariance(i, i) < c.covariance(i, i));
    }
    // The stated sigmas cover the actual error (quarter-pel field): within 5 sigma.
    CHECK(std::abs(a.forward_m - m.dx) < 5.0 * std::sqrt(a.covariance(0, 0)) + 1e-4);
    CHECK(std::abs(a.yaw_rad - m.dpsi) < 5.0 * std::sqrt(a.covariance(2, 2)) + 1e-4);
  }
}

TEST_CASE("planar: degenerate fields get their status", "[core][planar]") {
  const mvnav::CameraSetup s{};
  const mvnav::CameraModel cam(s);
  const mvnav::LookupTable lut(s);
  mvnav::MotionField empty(s.width_px, s.height_px);
  empty.reset(3, 0.3, mvnav::PictureType::kP, s.width_px, s.height_px);
  CHECK(mvnav::estimate_planar(empty, lut).status == PlanarStatus::kNoVectors);
  empty.set_type(mvnav::PictureType::kI);
  CHECK(mvnav::estimate_planar(empty, lut).status == PlanarStatus::kIntraFrame);
  empty.set_type(mvnav::PictureType::kUnknown);
  CHECK(mvnav::estimate_planar(empty, lut).status == PlanarStatus::kIntraFrame);

  const auto full = make_field(cam, 0.02, 0.0, deg_to_rad(1.0), 4);
  // Too few: only 11 vectors in the area.
  mvnav::MotionField few = full;
  few.mutable_vectors().clear();
  for (const auto& v : full.vectors())
    if (v.dst_y >= 150 && v.dst_y <= 200 && v.dst_x >= 64 && v.dst_x <= 256 && few.size() < 11) few.add(v);
  const auto fs = mvnav::estimate_planar(few, lut);
  CHECK(fs.status == PlanarStatus::kTooFewVectors);
  CHECK(fs.used == 11);
  CHECK(fs.forward_m == 0.0);
  // One more makes it estimable.
  for (const auto& v : full.vectors())
    if (v.dst_y >= 120 && v.dst_y < 150 && v.dst_x >= 64 && v.dst_x <= 256) {
      few.add(v);
      break;
    }
  CHECK(mvnav::estimate_planar(few, lut).status == PlanarStatus::kOk);

  // All vectors at one point: no rotation information.
  mvnav::MotionField one = full;
  one.mutable_vectors().clear();
  for (int i = 0; i < 40; ++i) one.add(full.vectors()[full.size() - 30]);
  const auto os = mvnav::estimate_planar(one, lut);
  CHECK(os.status == PlanarStatus::kDegenerate);
  CHECK(os.covariance == Eigen::Matrix3d::Zero());

  // Future references and rows above the area are not used.
  mvnav::MotionField fut = full;
  for (auto& v : fut.mutable_vectors()) v.source = 1;
  CHECK(mvnav::estimate_planar(fut, lut).status == PlanarStatus::kTooFewVectors);
  CHECK(mvnav::estimate_planar(full, lut, {.eval_top_fraction = 0.97}).status == PlanarStatus::kTooFewVectors);

  // Frame size mismatch is misuse.
  mvnav::MotionField wrong(640, 480);
  wrong.reset(1, 0.1, mvnav::PictureType::kP, 640, 480);
  wrong.add(full.vectors()[0]);
  CHECK_THROWS_AS(mvnav::estimate_planar(wrong, lut), mvnav::ConfigError);
}

TEST_CASE("planar: vectors at the search range are flagged", "[core][planar]") {
  const mvnav::CameraSetup s{};
  const mvnav::CameraModel cam(s);
  const mvnav::LookupTable lut(s);
  const auto f = make_field(cam, 0.05, 0.0, 0.0, 4);
  // |motion| of the evaluated area's vectors; a range 1 px above the 70th percentile puts
  // 30 % of them within 1 px of it (> at_limit_share = 20 %).
  std::vector<double> mags;
  for (const auto& v : f.vectors())
    if (v.dst_y >= 96) mags.push_back(std::max(std::abs(v.motion_px().x()), std::abs(v.motion_px().y())));
  std::sort(mags.begin(), mags.end());
  const double range = mags[mags.size() * 7 / 10] + 1.0;
  CHECK(mvnav::estimate_planar(f, lut).status == PlanarStatus::kOk);
  CHECK(mvnav::estimate_planar(f, lut, {.search_range_px = 64.0}).status == PlanarStatus::kOk);
  const auto lim = mvnav::estimate_planar(f, lut, {.search_range_px = range});
  CHECK(lim.status == PlanarStatus::kAtSearchLimit);
  CHECK(lim.forward_m == Approx(0.05).margin(0.001));  // still estimated
}

TEST_CASE("planar: blocks the fit puts past the frame edge are dropped even when their vector reads short",
          "[core][planar]") {
  // A backward step moves the floor up the image: the bottom rows' reference blocks lie below
  // the frame. An encoder matches them against its edge padding and the vector comes out
  // short (brick, bench: the bottom row by 1.9 px on average), often so short that the
  // measured reference overhangs by less than leaving_tolerance_px and passes the check on
  // the measured vector. Here every block whose true reference overhangs by > 2.5 px reads as
  // overhanging by 1 px; the rest of the field is exact. With the model check those blocks
  // are not used and the step is exact again; without it the robust fit only down-weights
  // them (on an exact field, to a bias of 2-5e-7 m; on real fields sigma is 0.3-0.5 px, not
  // 0.05, and their weight is ~40x larger).
  const mvnav::CameraSetup s{};
  const mvnav::CameraModel cam(s);
  const mvnav::LookupTable lut(s);
  for (const auto& m : {arc(-0.02, 0.0), arc(-0.03, deg_to_rad(-1.0)), arc(-0.015, deg_to_rad(0.8))}) {
    CAPTURE(m.dx, m.dy, m.dpsi);
    auto f = make_field(cam, m.dx, m.dy, m.dpsi, 65535);
    const int w = f.width_px(), h = f.height_px();
    int shortened = 0;  // ... and inside the frame across (the corners also overhang sideways)
    for (auto& v : f.mutable_vectors()) {
      if (v.dst_y < 0.4 * h) continue;
      const double over = v.dst_y + v.motion_px().y() + v.h * 0.5 - h;  // true overhang, px
      if (over > 2.5) {
        v.motion_y -= static_cast<std::int32_t>(std::lround((over - 1.0) * v.motion_scale));
        const double ref_x = v.dst_x + v.motion_px().x();
        if (ref_x - v.w * 0.5 >= -2.0 && ref_x + v.w * 0.5 <= w + 2.0) ++shortened;
      }
    }
    REQUIRE(shortened >= 15);  // most of the bottom row, at least
    const auto kept = mvnav::estimate_planar(f, lut, {.drop_leaving_by_model = false});
    const auto dropped = mvnav::estimate_planar(f, lut);
    REQUIRE(kept.status == PlanarStatus::kOk);
    REQUIRE(dropped.status == PlanarStatus::kOk);
    std::printf("planar edge blocks read short (%d): forward error %.2e m kept, %.2e m dropped\n", shortened,
                kept.forward_m - m.dx, dropped.forward_m - m.dx);
    CHECK(dropped.used == kept.used - shortened);
    CHECK(std::abs(kept.forward_m - m.dx) > 1e-8);
    CHECK(std::abs(dropped.forward_m - m.dx) < 1e-6);
    CHECK(std::abs(dropped.lateral_m - m.dy) < 1e-6);
    CHECK(std::abs(dropped.yaw_rad - m.dpsi) < 1e-6);
  }
}

TEST_CASE("planar: per-vector uses mark the injected outliers, the inliers and the unused", "[core][planar]") {
  const mvnav::CameraSetup s{};
  const mvnav::CameraModel cam(s);
  const mvnav::LookupTable lut(s);
  mvnav::PlanarEstimator est;
  std::vector<mvnav::PlanarVectorUse> uses;
  unsigned seed = 3;
  for (const auto& m : motions()) {
    CAPTURE(m.dx, m.dy, m.dpsi);
    const auto exact = make_field(cam, m.dx, m.dy, m.dpsi, 4);
    const auto f = with_outliers(exact, 0.3, 16.0, ++seed);
    const auto step = est.estimate(f, lut, uses);
    REQUIRE(step.status == PlanarStatus::kOk);
    REQUIRE(uses.size() == f.size());
    // Same step as without the output.
    CHECK(step.forward_m == est.estimate(f, lut).forward_m);
    int inliers = 0, replaced = 0, replaced_outlier = 0, exact_used = 0, exact_inlier = 0;
    for (std::size_t i = 0; i < f.size(); ++i) {
      const auto u = uses[i];
      inliers += u == mvnav::PlanarVectorUse::kInlier ? 1 : 0;
      if (f.vectors()[i].dst_y < 0.4 * f.height_px()) {
        CHECK(u == mvnav::PlanarVectorUse::kUnused);  // above the evaluated area
        continue;
      }
      if (f.vectors()[i] == exact.vectors()[i]) {
        if (u != mvnav::PlanarVectorUse::kUnused) ++exact_used;
        if (u == mvnav::PlanarVectorUse::kInlier) ++exact_inlier;
      } else {
        ++replaced;
        if (u != mvnav::PlanarVectorUse::kInlier) ++replaced_outlier;
      }
    }
    CHECK(inliers == step.inliers);
    CHECK(exact_inlier == exact_used);                 // every exact vector used is an inlier
    CHECK(replaced_outlier >= 0.9 * replaced);         // random ones rarely land on the truth
  }
  // No estimate: nothing is marked used.
  auto empty = make_field(cam, 0.02, 0.0, 0.0, 4);
  empty.mutable_vectors().resize(5);
  CHECK(est.estimate(empty, lut, uses).status == PlanarStatus::kTooFewVectors);
  CHECK(std::all_of(uses.begin(), uses.end(), [](auto u) { return u == mvnav::PlanarVectorUse::kUnused; }));
  CHECK(uses.size() == 5);
}

TEST_CASE("planar: the estimator object equals the pure function", "[core][planar]") {
  const mvnav::CameraSetup s{};
  const mvnav::CameraModel cam(s);
  const mvnav::LookupTable lut(s);
  mvnav::PlanarEstimator est;
  for (const auto& m : motions()) {
    const auto f = with_outliers(make_field(cam, m.dx, m.dy, m.dpsi, 4), 0.2, 10.0, 7);
    const auto a = mvnav::estimate_planar(f, lut);
    const auto b = est.estimate(f, lut);
    CHECK(a.status == b.status);
    CHECK(a.forward_m == b.forward_m);
    CHECK(a.lateral_m == b.lateral_m);
    CHECK(a.yaw_rad == b.yaw_rad);
    CHECK(a.covariance == b.covariance);
    CHECK(a.inliers == b.inliers);
  }
}

TEST_CASE("planar: params are validated", "[core][planar]") {
  CHECK_NOTHROW(mvnav::PlanarParams{}.validate());
  CHECK_THROWS_WITH(mvnav::PlanarParams{.eval_top_fraction = 1.0}.validate(),
                    Catch::Contains("eval_top_fraction"));
  CHECK_THROWS_WITH(mvnav::PlanarParams{.min_vectors = 2}.validate(), Catch::Contains("min_vectors"));
  CHECK_THROWS_WITH(mvnav::PlanarParams{.search_range_px = -1.0}.validate(), Catch::Contains("search_range_px"));
  CHECK_THROWS_WITH(mvnav::PlanarParams{.cauchy_c = 0.0}.validate(), Catch::Contains("cauchy_c"));
  CHECK_THROWS_WITH(mvnav::PlanarParams{.min_sigma_px = -1.0}.validate(), Catch::Contains("min_sigma_px"));
  CHECK_THROWS_WITH(mvnav::PlanarParams{.lever_arm_m = 0.0}.validate(), Catch::Contains("lever_arm_m"));
  CHECK_THROWS_AS(mvnav::PlanarEstimator(mvnav::PlanarParams{.irls_iterations = 0}), mvnav::ConfigError);
  CHECK(std::string(mvnav::to_string(PlanarStatus::kDegenerate)) == "degenerate");
}

// Which estimator: worst errors over the motion set, quarter-pel, with 0 and 30 % outliers
// (16 px random vectors), for the variants the params allow.
TEST_CASE("planar: estimator comparison", "[.][planar-compare]") {
  const mvnav::CameraSetup s{};
  const mvnav::CameraModel cam(s);
  const mvnav::LookupTable lut(s);
  struct Variant {
    const char* name;
    mvnav::PlanarParams params;
  };
  const std::vector<Variant> variants = {
      {"default (MSAC start, Cauchy IRLS, 1/scale^2)", {}},
      {"no scale weighting", {.scale_weighting = false}},
      {"unweighted start (no MSAC)", {.ransac_iterations = 0}},
      {"plain least squares (1 step, no MSAC)", {.ransac_iterations = 0, .irls_iterations = 1, .cauchy_c = 1e9}},
      {"Cauchy c = 1", {.cauchy_c = 1.0}},
      {"Cauchy c = 5", {.cauchy_c = 5.0}},
  };
  for (const double share : {0.0, 0.3, 0.45, -0.3, -0.4}) {  // negative: coherent 12 px offset
    for (const auto& var : variants) {
      double wt = 0.0, wy = 0.0, st = 0.0;
      int n = 0;
      unsigned seed = 1;
      for (const auto& m : motions())
        for (int rep = 0; rep < 10; ++rep, ++seed) {
          const auto f0 = make_field(cam, m.dx, m.dy, m.dpsi, 4);
          const auto f = share >= 0.0 ? with_outliers(f0, share, 16.0, seed)
                                      : with_offset_outliers(f0, -share, 0.0, -12.0, seed);
          const auto step = mvnav::estimate_planar(f, lut, var.params);
          const double et = std::hypot(step.forward_m - m.dx, step.lateral_m - m.dy);
          wt = std::max(wt, et);
          wy = std::max(wy, std::abs(step.yaw_rad - m.dpsi));
          st += et * et;
          ++n;
        }
      std::printf("outliers %3.0f %%  %-48s worst |t| %7.3f mm  rms %7.3f mm  worst yaw %.4f deg\n", share * 100,
                  var.name, wt * 1e3, std::sqrt(st / n) * 1e3, mvnav::rad_to_deg(wy));
    }
  }
}

TEST_CASE("planar: benchmark", "[.][bench]") {
  const mvnav::CameraSetup s{};
  const mvnav::CameraModel cam(s);
  const mvnav::LookupTable lut(s);
  const auto f = with_outliers(make_field(cam, 0.03, 0.0, deg_to_rad(1.0), 4), 0.3, 16.0, 3);
  REQUIRE(f.size() == 300);
  const std::vector<std::pair<const char*, mvnav::PlanarParams>> variants = {
      {"default", {}}, {"no MSAC", {.ransac_iterations = 0}}, {"1 IRLS step", {.irls_iterations = 1}}};
  for (const auto& [name, params] : variants) {
    mvnav::PlanarEstimator est(params);
    const int n = 2000;
    double sink = 0.0;
    (void)est.estimate(f, lut);  // warm-up: buffers grow once
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < n; ++i) sink += est.estimate(f, lut).forward_m;
    const auto t1 = std::chrono::steady_clock::now();
    const double us = std::chrono::duration<double, std::micro>(t1 - t0).count() / n;
    std::printf("planar %-12s %.1f us/frame (300 vectors, 30 %% outliers), %d IRLS steps, checksum %.6f\n", name, us,
                est.estimate(f, lut).iterations, sink / n);
    CHECK(us > 0.0);
  }
}

TEST_CASE("planar: PlanarOdometry integrates arcs, repeats the step over an I-frame, stops otherwise",
          "[core][planar]") {
  const mvnav::CameraSetup s{};
  const mvnav::CameraModel cam(s);
  mvnav::PlanarOdometry odo(s);
  const double dx = 0.012, dpsi = mvnav::deg_to_rad(0.8);
  mvnav::Pose2 truth;
  for (int i = 0; i < 20; ++i) {
    mvnav::MotionField f = make_field(cam, dx, 0.0, dpsi, 4);
    f.set_frame_index(i);
    if (i == 10) {  // an I-frame: no vectors, the previous step is assumed
      f.mutable_vectors().clear();
      f.set_type(mvnav::PictureType::kI);
    }
    (void)odo.update(f);
    truth = mvnav::compose(truth, mvnav::Pose2{dx, 0.0, dpsi});
  }
  CHECK(odo.frames() == 20);
  // Quarter-pel fields: ~0.03 mm and 2e-5 rad per frame measured. A STOP instead of the
  // repeated step at the I-frame would be 12 mm and 14 mrad short, far outside these margins.
  CHECK(odo.distance_m() == Approx(20 * dx).margin(2e-3));
  CHECK(odo.turn_rad() == Approx(20 * dpsi).margin(2e-3));
  CHECK(odo.pose().x_m == Approx(truth.x_m).margin(2e-3));
  CHECK(odo.pose().y_m == Approx(truth.y_m).margin(2e-3));
  // An empty P-frame is STOP: a zero step.
  mvnav::MotionField empty;
  empty.reset(20, 2.0, mvnav::PictureType::kP, 320, 240);
  const auto& st = odo.update(empty);
  CHECK(st.forward_m == 0.0);
  CHECK(st.yaw_rad == 0.0);
  CHECK(st.dominant == mvnav::MotionClass::kStop);
}
