// The planar precipice method (PrecipiceMethod::kPlanar) on motion fields built from the
// exact camera model: patches judged against the floor motion a rigid (v, w) step predicts,
// on arcs as on straight runs; a lower floor seen through the flat-floor table reads
// h/(h+H) of the step whatever the path; lost data after motion vs a stop.
#include "catch.hpp"
#include "synthetic_field.hpp"

#include "mvnav/camera.hpp"
#include "mvnav/error.hpp"
#include "mvnav/geometry.hpp"
#include "mvnav/planar.hpp"
#include "mvnav/precipice.hpp"

#include <cmath>
#include <vector>

using mvnav::CliffState;
using mvnav::DangerReason;
using mvnav::PrecipiceParams;

namespace {

/// A rigid step as the planar method gives it.
mvnav::OdometryStep rigid(double dx_m, double dy_m, double dpsi_rad) {
  mvnav::OdometryStep s;
  s.status = mvnav::StepStatus::kOk;
  s.motion = mvnav::MotionClass::kForward;
  s.valid_blocks = 100;
  s.forward_m = dx_m;
  s.lateral_m = dy_m;
  s.yaw_rad = dpsi_rad;
  s.rigid = true;
  return s;
}

/// The chord of a constant (v, w) arc over one frame: T_prev_cur of a step `ds_m` along an
/// arc of signed radius `radius_m` (0: straight).
mvnav::Pose2 arc_step(double ds_m, double radius_m) {
  if (radius_m == 0.0) return {ds_m, 0.0, 0.0};
  const double psi = ds_m / radius_m;
  return {radius_m * std::sin(psi), radius_m * (1.0 - std::cos(psi)), psi};
}

/// The exact field of step T over a floor `drop_m` below the camera's floor everywhere the
/// floor point seen now lies beyond `edge_x_m` (robot frame x; infinity: no edge). A lower
/// floor point p seen at flat-floor point a = c + (p - c) h / (h + H), c the camera's foot.
mvnav::MotionField field_over(const mvnav::CameraModel& cam, const mvnav::Pose2& T, double edge_x_m, double drop_m,
                              std::int64_t index, double fps = 10.0) {
  const auto& s = cam.setup();
  mvnav::MotionField f(s.width_px, s.height_px);
  f.reset(index, static_cast<double>(index) / fps, mvnav::PictureType::kP, s.width_px, s.height_px);
  const double h = s.height_m;
  const Eigen::Vector2d c(s.offset_m, 0.0);
  for (int r = 0; r < f.mb_rows(); ++r)
    for (int col = 0; col < f.mb_cols(); ++col) {
      const Eigen::Vector2d dst(col * 16 + 8, r * 16 + 8);
      const auto a_cur = cam.floor_point_robot(dst);
      if (!a_cur) continue;
      const bool lower = a_cur->x() > edge_x_m;
      const double k = lower ? h / (h + drop_m) : 1.0;
      const Eigen::Vector2d p_cur = c + (*a_cur - c) / k;
      const Eigen::Vector2d p_prev = T.transform(p_cur);
      const Eigen::Vector2d a_prev = c + (p_prev - c) * k;
      const auto ref = cam.project_robot({a_prev.x(), a_prev.y(), 0.0});
      if (!ref) continue;
      mvnav::BlockVector v;
      v.source = -1;
      v.dst_x = static_cast<std::int16_t>(dst.x());
      v.dst_y = static_cast<std::int16_t>(dst.y());
      v.motion_scale = 4;
      v.motion_x = static_cast<std::int32_t>(std::lround((ref->x() - dst.x()) * 4));
      v.motion_y = static_cast<std::int32_t>(std::lround((ref->y() - dst.y()) * 4));
      v.src_x = static_cast<std::int16_t>(v.dst_x + v.motion_x / 4);
      v.src_y = static_cast<std::int16_t>(v.dst_y + v.motion_y / 4);
      f.add(v);
    }
  return f;
}

/// A P-frame whose vectors are all zero (a still picture, or plain paper filling the view).
mvnav::MotionField still(const mvnav::CameraModel& cam, std::int64_t index) {
  auto f = mvnav::testing::exact_field(cam, 0.0, 0.0, 0.0, 4);
  f.set_frame_index(index);
  f.set_time_s(static_cast<double>(index) / 10.0);
  return f;
}

}  // namespace

TEST_CASE("planar precipice: on arcs every patch of a flat floor reads the step's forward motion",
          "[core][precipice][cliff-planar]") {
  const mvnav::CameraSetup setup{};
  const mvnav::CameraModel cam(setup);
  const mvnav::LookupTable lut(setup);
  const PrecipiceParams params = PrecipiceParams::planar();
  for (const double radius : {1.0, -1.0, 2.0, -3.0, 0.0}) {
    INFO("radius " << radius << " m");
    const mvnav::Pose2 T = arc_step(0.025, radius);
    const auto field = field_over(cam, T, std::numeric_limits<double>::infinity(), 0.0, 1);
    const auto ev = mvnav::evaluate_bands(field, lut, params, std::nan(""), {1.0, 1.0, 1.0}, T);
    for (const auto& band : ev) {
      CHECK(band.valid_patches == mvnav::kPatchesPerBand);
      for (const double v : band.patch_step_m) CHECK(v == Approx(T.x_m).epsilon(0.04));
    }
    // The per-row table value of the other methods differs from side to side on an arc.
    if (radius != 0.0 && std::abs(radius) <= 1.0) {
      const auto lut_ev = mvnav::evaluate_bands(field, lut, params, std::nan(""));
      const auto& far = lut_ev[0].patch_step_m;
      CHECK(std::abs(far.front() - far.back()) > 0.15 * T.x_m);
    }
  }
}

TEST_CASE("planar precipice: a floor H lower reads h/(h+H) of the step on any path", "[core][precipice][cliff-planar]") {
  const mvnav::CameraSetup setup{};
  const mvnav::CameraModel cam(setup);
  const mvnav::LookupTable lut(setup);
  const PrecipiceParams params = PrecipiceParams::planar();
  for (const double drop : {0.10, 0.18, 1.5})
    for (const double radius : {0.0, 1.0, -2.0}) {
      INFO("drop " << drop << " m, radius " << radius << " m");
      const mvnav::Pose2 T = arc_step(0.03, radius);
      const auto field = field_over(cam, T, 0.0, drop, 1);  // the whole view beyond the edge
      const double k = setup.height_m / (setup.height_m + drop);
      const auto ev = mvnav::evaluate_bands(field, lut, params, T.x_m, {1.0, 1.0, 1.0}, T);
      for (const auto& band : ev)
        for (std::size_t p = 0; p < band.patch_step_m.size(); ++p) {
          if (band.patch_vectors[p] == 0) continue;  // a stairwell's far floor leaves the frame
          CHECK(band.patch_step_m[p] == Approx(k * T.x_m).margin(0.08 * T.x_m));
          CHECK_FALSE(band.patch_valid[p]);
        }
    }
}

TEST_CASE("planar precipice: an arc approach to a step raises PANIC before the edge reaches the view's bottom",
          "[core][precipice][cliff-planar]") {
  const mvnav::CameraSetup setup{};
  const mvnav::CameraModel cam(setup);
  const mvnav::LookupTable lut(setup);
  const double bottom_m = lut.geometry().bottom_distance_m + setup.offset_m;  // robot frame x of the view's bottom
  for (const double radius : {1.5, -2.5}) {
    INFO("radius " << radius << " m");
    mvnav::PrecipiceDetector det(lut, PrecipiceParams::planar());
    const mvnav::Pose2 T = arc_step(0.02, radius);
    double edge_x = 1.6;  // ahead of the rotation centre, along the current heading
    bool panic = false;
    double panic_at = 0.0;
    for (int i = 1; i < 80 && !panic; ++i, edge_x -= T.x_m) {
      const auto& r = det.update(field_over(cam, T, edge_x, 0.18, i), rigid(T.x_m, T.y_m, T.yaw_rad));
      CHECK(r.judged);
      if (r.panic) {
        panic = true;
        panic_at = edge_x;
        CHECK(r.reason == DangerReason::kEdge);
      }
    }
    REQUIRE(panic);
    CHECK(panic_at - setup.offset_m >= 0.15);  // camera foot point to the edge
    CHECK(panic_at > bottom_m - 0.1);
  }
}

TEST_CASE("planar precipice: motion that vanishes is PANIC, a deceleration to rest is a stop",
          "[core][precipice][cliff-planar]") {
  const mvnav::CameraSetup setup{};
  const mvnav::CameraModel cam(setup);
  const mvnav::LookupTable lut(setup);
  mvnav::PrecipiceContext ctx;
  ctx.frame_period_s = 0.1;
  SECTION("at 25 cm/s the view freezes from one frame to the next: view lost, held") {
    mvnav::PrecipiceDetector det(lut, PrecipiceParams::planar());
    std::int64_t i = 1;
    for (; i < 20; ++i) CHECK_FALSE(det.update(field_over(cam, arc_step(0.025, 2.0), 1e9, 0.0, i), rigid(0.025, 0.0003, 0.0125), ctx).panic);
    for (int k = 0; k < 5; ++k, ++i) {
      const auto& r = det.update(still(cam, i), rigid(0.0, 0.0, 0.0), ctx);
      CHECK(r.panic);
      CHECK(r.reason == DangerReason::kViewLost);
    }
    // Measured forward motion again: judged, clear.
    for (int k = 0; k < 4; ++k, ++i) det.update(field_over(cam, arc_step(0.025, 2.0), 1e9, 0.0, i), rigid(0.025, 0.0003, 0.0125), ctx);
    CHECK_FALSE(det.last_report().panic);
  }
  SECTION("30 cm/s to rest at 300 mm/s^2 (3 mm less per frame at 10 fps): no PANIC") {
    mvnav::PrecipiceDetector det(lut, PrecipiceParams::planar());
    std::int64_t i = 1;
    for (; i < 15; ++i) det.update(field_over(cam, {0.03, 0.0, 0.0}, 1e9, 0.0, i), rigid(0.03, 0.0, 0.0), ctx);
    for (double s = 0.027; s > 0.0005; s -= 0.003, ++i) {
      const auto& r = det.update(field_over(cam, {s, 0.0, 0.0}, 1e9, 0.0, i), rigid(s, 0.0, 0.0), ctx);
      CHECK_FALSE(r.panic);
    }
    for (int k = 0; k < 10; ++k, ++i) {
      const auto& r = det.update(still(cam, i), rigid(0.0, 0.0, 0.0), ctx);
      CHECK_FALSE(r.panic);
      CHECK_FALSE(r.forward);
    }
  }
  SECTION("a stop while the far view has been emptying is PANIC") {
    mvnav::PrecipiceDetector det(lut, PrecipiceParams::planar());
    std::int64_t i = 1;
    for (; i < 15; ++i) det.update(field_over(cam, {0.005, 0.0, 0.0}, 1e9, 0.0, i), rigid(0.005, 0.0, 0.0), ctx);
    // Paper over the WATCHING and WARNING bands (no vectors there) until WATCHING is raised.
    const auto layout = det.layout();
    auto paper_far = [&](std::int64_t index) {
      auto f = field_over(cam, {0.005, 0.0, 0.0}, 1e9, 0.0, index);
      auto& v = f.mutable_vectors();
      std::erase_if(v, [&](const mvnav::BlockVector& b) { return b.dst_y / 16 < layout.bands[2][0].row_begin; });
      return f;
    };
    for (int k = 0; k < 4; ++k, ++i) det.update(paper_far(i), rigid(0.005, 0.0, 0.0), ctx);
    REQUIRE(det.last_report().watching);
    // At 5 cm/s a stop within one frame is within max_decel_m_s2, but the view was emptying.
    const auto& r = det.update(still(cam, i), rigid(0.0, 0.0, 0.0), ctx);
    CHECK(r.panic);
    CHECK(r.reason == DangerReason::kViewLost);
  }
  SECTION("turning in place and reversing are reported, not judged") {
    mvnav::PrecipiceDetector det(lut, PrecipiceParams::planar());
    for (std::int64_t i = 1; i < 12; ++i) {
      const mvnav::Pose2 T = i < 6 ? mvnav::Pose2{0.0, 0.0, 0.03} : mvnav::Pose2{-0.02, 0.0, 0.0};
      const auto& r = det.update(field_over(cam, T, 0.5, 1.5, i), rigid(T.x_m, T.y_m, T.yaw_rad), ctx);
      CHECK_FALSE(r.judged);
      CHECK_FALSE(r.panic);
      CHECK(r.state == CliffState::kClear);
    }
  }
}

TEST_CASE("planar precipice: to_odometry_step keeps the rigid motion and maps the status", "[core][precipice][cliff-planar]") {
  mvnav::PlanarStep p;
  p.status = mvnav::PlanarStatus::kAtSearchLimit;
  p.forward_m = 0.02;
  p.lateral_m = 0.001;
  p.yaw_rad = 0.01;
  p.inliers = 77;
  p.dominant = mvnav::MotionClass::kForward;
  auto s = mvnav::to_odometry_step(p);
  CHECK(s.status == mvnav::StepStatus::kOk);
  CHECK(s.rigid);
  CHECK(s.forward_m == 0.02);
  CHECK(s.lateral_m == 0.001);
  CHECK(s.yaw_rad == 0.01);
  CHECK(s.valid_blocks == 77);
  p.status = mvnav::PlanarStatus::kDegenerate;
  s = mvnav::to_odometry_step(p);
  CHECK(s.status == mvnav::StepStatus::kTooFewValid);
  CHECK(s.forward_m == 0.0);
  CHECK(s.motion == mvnav::MotionClass::kStop);
  p.status = mvnav::PlanarStatus::kIntraFrame;
  CHECK(mvnav::to_odometry_step(p).status == mvnav::StepStatus::kIntraFrame);
  CHECK_THROWS_AS(PrecipiceParams{.min_forward_step_m = 0.0}.validate(), mvnav::ConfigError);
  CHECK_THROWS_AS(PrecipiceParams{.max_decel_m_s2 = -1.0}.validate(), mvnav::ConfigError);
  CHECK(to_string(DangerReason::kViewLost) == "view lost");
  CHECK(to_string(mvnav::PrecipiceMethod::kPlanar) == "planar");
}
