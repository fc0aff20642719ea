// The renderer checked against the analytic camera model (CameraModel::project_robot), not
// against itself: where a floor point appears, where a floor edge appears, what lies
// beyond it, and how the floor moves under each macroblock for a pure forward and a pure
// turn step (measured on the rendered images by sub-pixel affine Lucas-Kanade).
#include "catch.hpp"

#include "mvnav/camera.hpp"
#include "mvnav/error.hpp"
#include "mvnav/sim/procedural.hpp"
#include "mvnav/sim/renderer.hpp"
#include "mvnav/sim/trajectory.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <vector>

using namespace mvnav;
using namespace mvnav::sim;

namespace {

/// A small Gaussian dot on a uniform background, filtered analytically: a box of width D
/// has variance D^2/12, and a Gaussian blurred by it stays close to a Gaussian.
class DotSurface final : public Surface {
 public:
  DotSurface(double x_m, double y_m, double sigma_m) : x_(x_m), y_(y_m), s2_(sigma_m * sigma_m) {}
  [[nodiscard]] float sample(float x, float y, float footprint) const override {
    const double s2 = s2_ + static_cast<double>(footprint) * footprint / 12.0;
    const double r2 = (x - x_) * (x - x_) + (y - y_) * (y - y_);
    return static_cast<float>(kBackground + kPeak * (s2_ / s2) * std::exp(-0.5 * r2 / s2));
  }
  static constexpr double kBackground = 0.2;
  static constexpr double kPeak = 0.6;

 private:
  double x_, y_, s2_;
};

struct Image {
  int w = 0, h = 0;
  std::vector<float> v;
  [[nodiscard]] double at(int x, int y) const {
    return v[static_cast<std::size_t>(std::clamp(y, 0, h - 1)) * static_cast<std::size_t>(w) +
             static_cast<std::size_t>(std::clamp(x, 0, w - 1))];
  }
  /// Catmull-Rom interpolation at a continuous pixel position (pixel centres at +0.5).
  [[nodiscard]] double cubic(double u, double v_px) const {
    const double x = u - 0.5, y = v_px - 0.5;
    const int i = static_cast<int>(std::floor(x)), j = static_cast<int>(std::floor(y));
    const double fx = x - i, fy = y - j;
    auto wts = [](double t, double* k) {
      k[0] = 0.5 * (-t + 2 * t * t - t * t * t);
      k[1] = 0.5 * (2 - 5 * t * t + 3 * t * t * t);
      k[2] = 0.5 * (t + 4 * t * t - 3 * t * t * t);
      k[3] = 0.5 * (-t * t + t * t * t);
    };
    double kx[4], ky[4];
    wts(fx, kx);
    wts(fy, ky);
    double s = 0.0;
    for (int b = 0; b < 4; ++b)
      for (int a = 0; a < 4; ++a) s += kx[a] * ky[b] * at(i - 1 + a, j - 1 + b);
    return s;
  }
};

Image render(FloorRenderer& r, const Pose2& pose) {
  Image img;
  img.w = r.camera().setup().width_px;
  img.h = r.camera().setup().height_px;
  r.render(pose, img.v);
  return img;
}

/// Centroid of (image - background) in a window around `guess`.
Eigen::Vector2d centroid(const Image& img, const Eigen::Vector2d& guess, int half) {
  double s = 0.0, su = 0.0, sv = 0.0;
  const int cu = static_cast<int>(guess.x()), cv = static_cast<int>(guess.y());
  for (int v = cv - half; v <= cv + half; ++v)
    for (int u = cu - half; u <= cu + half; ++u) {
      const double w = img.at(u, v) - DotSurface::kBackground;
      s += w;
      su += w * (u + 0.5);
      sv += w * (v + 0.5);
    }
  return {su / s, sv / s};
}

/// Where the content of `a` around block centre `c` (16x16 block) went in `b`: affine
/// Lucas-Kanade (Gauss-Newton on b(x + t + A (x - c)) = a(x)), started from an integer
/// SSD search within +-3 px of `start`. Returns the displacement t of the block centre.
std::optional<Eigen::Vector2d> track_block(const Image& a, const Image& b, const Eigen::Vector2d& c,
                                           const Eigen::Vector2d& start) {
  const int half = 8;
  std::vector<Eigen::Vector2d> pts;
  for (int j = -half; j < half; ++j)
    for (int i = -half; i < half; ++i) pts.emplace_back(c.x() + i + 0.5, c.y() + j + 0.5);
  auto ref = [&](const Eigen::Vector2d& p) { return a.at(static_cast<int>(p.x()), static_cast<int>(p.y())); };
  double best = 1e300;
  Eigen::Vector2d t = start;
  for (int dy = -3; dy <= 3; ++dy)
    for (int dx = -3; dx <= 3; ++dx) {
      const Eigen::Vector2d d(std::round(start.x()) + dx, std::round(start.y()) + dy);
      double ssd = 0.0;
      for (const auto& p : pts) ssd += std::pow(b.cubic(p.x() + d.x(), p.y() + d.y()) - ref(p), 2);
      if (ssd < best) {
        best = ssd;
        t = d;
      }
    }
  Eigen::Matrix2d A = Eigen::Matrix2d::Zero();
  for (int it = 0; it < 30; ++it) {
    Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
    for (const auto& p : pts) {
      const Eigen::Vector2d q = p + t + A * (p - c);
      const double e = b.cubic(q.x(), q.y()) - ref(p);
      const double gx = 0.5 * (b.cubic(q.x() + 1, q.y()) - b.cubic(q.x() - 1, q.y()));
      const double gy = 0.5 * (b.cubic(q.x(), q.y() + 1) - b.cubic(q.x(), q.y() - 1));
      const Eigen::Vector2d r = p - c;
      Eigen::Matrix<double, 6, 1> jac;
      jac << gx, gy, gx * r.x(), gx * r.y(), gy * r.x(), gy * r.y();
      H += jac * jac.transpose();
      g += jac * e;
    }
    const Eigen::Matrix<double, 6, 1> step = H.ldlt().solve(-g);
    t += step.head<2>();
    A(0, 0) += step(2);
    A(0, 1) += step(3);
    A(1, 0) += step(4);
    A(1, 1) += step(5);
    if (step.head<2>().norm() < 1e-5) break;
  }
  if (!t.allFinite()) return std::nullopt;
  return t;
}

/// Where the floor under pixel p at pose0 appears at pose1, by the camera model alone.
std::optional<Eigen::Vector2d> predict(const CameraModel& cam, const Pose2& pose0, const Pose2& pose1,
                                       const Eigen::Vector2d& p) {
  const auto f0 = cam.floor_point_robot(p);
  if (!f0) return std::nullopt;
  const Eigen::Vector2d world = pose0.transform(*f0);
  const Eigen::Vector2d f1 = pose1.inverse().transform(world);
  return cam.project_robot({f1.x(), f1.y(), 0.0});
}

struct MotionStats {
  int blocks = 0;
  double max_err = 0.0;
  double mean_err = 0.0;
  double max_motion = 0.0;
};

/// Tracks every 16x16 macroblock between the renders at pose0 and pose1 and compares
/// with the model's prediction.
MotionStats check_motion(FloorRenderer& r, const Pose2& pose0, const Pose2& pose1) {
  const Image a = render(r, pose0);
  const Image b = render(r, pose1);
  const CameraModel& cam = r.camera();
  MotionStats st;
  std::vector<double> errs;
  for (int my = 0; my < a.h / 16; ++my)
    for (int mx = 0; mx < a.w / 16; ++mx) {
      const Eigen::Vector2d c(mx * 16 + 8, my * 16 + 8);
      const auto pred = predict(cam, pose0, pose1, c);
      if (!pred) continue;
      const Eigen::Vector2d d = *pred - c;
      // The block must stay inside the next frame (with room for the interpolation).
      if (pred->x() < 11 || pred->x() > a.w - 11 || pred->y() < 11 || pred->y() > a.h - 11) continue;
      const auto t = track_block(a, b, c, d);
      REQUIRE(t);
      const double e = (*t - d).norm();
      INFO("block centre " << c.transpose() << " predicted " << d.transpose() << " measured " << t->transpose());
      CHECK(e < 0.15);
      errs.push_back(e);
      st.max_err = std::max(st.max_err, e);
      st.max_motion = std::max(st.max_motion, d.norm());
    }
  st.blocks = static_cast<int>(errs.size());
  for (const double e : errs) st.mean_err += e / static_cast<double>(errs.size());
  return st;
}

}  // namespace

TEST_CASE("A floor dot appears where the camera model projects it", "[sim][renderer]") {
  SceneParams scene;
  const CameraModel cam(scene.camera);
  struct Case {
    Pose2 pose;
    Eigen::Vector2d dot_robot;  // where the dot is, in the robot frame of `pose`
  };
  const Case cases[] = {
      {{}, {0.34 + 1.0, 0.0}},                  // on the optical axis
      {{}, {0.34 + 0.62, 0.11}},                // near, left
      {{0.3, -0.2, 0.4}, {0.34 + 0.8, -0.2}},   // another pose, right
      {{-1.0, 2.0, -2.5}, {0.34 + 2.0, 0.35}},  // far
  };
  for (const Case& k : cases) {
    const Eigen::Vector2d world = k.pose.transform(k.dot_robot);
    FloorRenderer r(scene, std::make_shared<DotSurface>(world.x(), world.y(), 0.003));
    const Image img = render(r, k.pose);
    const auto expected = cam.project_robot({k.dot_robot.x(), k.dot_robot.y(), 0.0});
    REQUIRE(expected);
    const Eigen::Vector2d got = centroid(img, *expected, 12);
    INFO("dot " << k.dot_robot.transpose() << " expected " << expected->transpose() << " got " << got.transpose());
    CHECK((got - *expected).norm() < 0.05);
  }
}

TEST_CASE("A pure forward step moves the floor under each macroblock as the geometry predicts",
          "[sim][renderer]") {
  SceneParams scene;
  FloorRenderer r(scene, make_procedural_surface(SurfaceKind::kCarpet, 5, 512));
  const Pose2 p0{0.1, 0.05, 0.0};
  const Pose2 p1 = integrate_arc(p0, 0.15, 0.0, 0.1);  // 15 cm/s at 10 fps
  const MotionStats st = check_motion(r, p0, p1);
  INFO("blocks " << st.blocks << " mean error " << st.mean_err << " max error " << st.max_err);
  CHECK(st.blocks > 200);
  CHECK(st.max_motion > 4.0);
  CHECK(st.mean_err < 0.05);
}

TEST_CASE("A pure turn moves the floor under each macroblock as the geometry predicts", "[sim][renderer]") {
  SceneParams scene;
  FloorRenderer r(scene, make_procedural_surface(SurfaceKind::kCarpet, 6, 512));
  const Pose2 p0{-0.2, 0.3, 0.5};
  const Pose2 p1 = integrate_arc(p0, 0.0, 10.0 * std::numbers::pi / 180.0, 0.1);  // 10 deg/s at 10 fps
  const MotionStats st = check_motion(r, p0, p1);
  INFO("blocks " << st.blocks << " mean error " << st.mean_err << " max error " << st.max_err);
  CHECK(st.blocks > 200);
  CHECK(st.max_motion > 8.0);
  CHECK(st.mean_err < 0.05);
}

TEST_CASE("A floor edge to a void appears where the camera model projects the edge line", "[sim][renderer]") {
  SceneParams scene;
  FloorEdge edge;
  edge.kind = EdgeKind::kVoid;
  edge.distance_m = 1.0;
  edge.angle_rad = 0.3;
  scene.edge = edge;
  FloorRenderer r(scene, std::make_shared<ConstantSurface>(1.0f));
  const Image img = render(r, {});
  const CameraModel cam(scene.camera);
  // Two points of the edge line (start frame = robot frame at the start pose).
  const Eigen::Vector2d n(std::cos(edge.angle_rad), std::sin(edge.angle_rad));
  const Eigen::Vector2d on = Eigen::Vector2d(scene.camera.offset_m, 0.0) + edge.distance_m * n;
  const Eigen::Vector2d along(-n.y(), n.x());
  const auto e1 = cam.project_robot({on.x() - 0.3 * along.x(), on.y() - 0.3 * along.y(), 0.0});
  const auto e2 = cam.project_robot({on.x() + 0.3 * along.x(), on.y() + 0.3 * along.y(), 0.0});
  REQUIRE(e1);
  REQUIRE(e2);
  for (int u = 20; u < 300; u += 20) {
    // The floor is white, the void black: a column's sum is how many pixels of floor it holds.
    double floor_px = 0.0;
    for (int v = 0; v < img.h; ++v) floor_px += img.at(u, v);
    const double uc = u + 0.5;
    const double v_edge = e1->y() + (e2->y() - e1->y()) * (uc - e1->x()) / (e2->x() - e1->x());
    INFO("column " << u);
    CHECK(img.h - floor_px == Approx(v_edge).margin(0.25));
  }
}

TEST_CASE("Beyond a drop edge the lower floor is seen through exact ray-plane intersection", "[sim][renderer]") {
  SceneParams scene;
  FloorEdge edge;
  edge.kind = EdgeKind::kDrop;
  edge.distance_m = 0.8;
  edge.drop_m = 0.25;
  scene.edge = edge;
  const CameraModel cam(scene.camera);
  // A dot beyond the edge lies on the lower floor (z = -drop) ...
  const Eigen::Vector3d low(0.34 + 0.8 + 0.4, -0.05, -0.25);
  {
    FloorRenderer r(scene, std::make_shared<DotSurface>(low.x(), low.y(), 0.004));
    const Image img = render(r, {});
    const auto expected = cam.project_robot(low);
    REQUIRE(expected);
    const Eigen::Vector2d got = centroid(img, *expected, 10);
    INFO("expected " << expected->transpose() << " got " << got.transpose());
    CHECK((got - *expected).norm() < 0.05);
    // ... and is not where the same floor point would be at z = 0.
    CHECK((got - *cam.project_robot({low.x(), low.y(), 0.0})).norm() > 10.0);
  }
  // A dot before the edge stays on the upper floor.
  const Eigen::Vector3d high(0.34 + 0.8 - 0.15, 0.04, 0.0);
  {
    FloorRenderer r(scene, std::make_shared<DotSurface>(high.x(), high.y(), 0.004));
    const Image img = render(r, {});
    const auto expected = cam.project_robot(high);
    CHECK((centroid(img, *expected, 10) - *expected).norm() < 0.05);
  }
}

TEST_CASE("Seen from beyond a drop edge, looking back, the face and both floors show", "[sim][renderer]") {
  SceneParams scene;
  FloorEdge edge;
  edge.kind = EdgeKind::kDrop;
  edge.distance_m = 0.0;  // the edge through the camera's start foot point
  edge.drop_m = 0.2;
  edge.lower_gain = 0.5f;
  edge.face_reflectance = 0.25f;
  scene.edge = edge;
  FloorRenderer r(scene, std::make_shared<ConstantSurface>(1.0f));
  // Camera foot 1 m beyond the edge, looking back at it (yaw pi): the rotation centre is at
  // x = 0.34 + 1 + 0.34.
  const Pose2 pose{0.34 + 1.0 + 0.34, 0.0, std::numbers::pi};
  const Image img = render(r, pose);
  const CameraModel cam(scene.camera);
  const double h = scene.camera.height_m;
  // Upper-floor hit at ground distance g from the foot: beyond the edge (g < 1) the ray goes
  // on to the lower floor at g (h + drop) / h, which is back on the upper side (face) when > 1.
  auto row_of = [&](double g) { return cam.project_robot({0.34 + g, 0.0, 0.0})->y(); };
  const double g_face = 1.0 * h / (h + 0.2);  // below this the lower floor is seen
  const int v_lower = static_cast<int>(row_of(0.5 * (0.52 + g_face)));
  const int v_face = static_cast<int>(row_of(0.5 * (g_face + 1.0)));
  const int v_upper = static_cast<int>(row_of(1.6));
  CHECK(img.at(160, v_lower) == Approx(0.5).margin(1e-6));
  CHECK(img.at(160, v_face) == Approx(0.25).margin(1e-6));
  CHECK(img.at(160, v_upper) == Approx(1.0).margin(1e-6));
}

TEST_CASE("White paper beyond an edge, and a textureless rectangle, are uniform", "[sim][renderer]") {
  SceneParams scene;
  FloorEdge edge;
  edge.kind = EdgeKind::kPaper;
  edge.distance_m = 1.2;
  scene.edge = edge;
  FloorRect rect;
  rect.center_x_m = 0.34 + 0.7;
  rect.center_y_m = 0.0;
  rect.length_m = 0.1;
  rect.width_m = 0.2;
  rect.reflectance = 0.6f;
  scene.rects.push_back(rect);
  FloorRenderer r(scene, make_procedural_surface(SurfaceKind::kCarpet, 1, 256));
  const Image img = render(r, {});
  const CameraModel cam(scene.camera);
  const auto beyond = cam.project_robot({0.34 + 1.6, 0.1, 0.0});
  const auto inside = cam.project_robot({0.34 + 0.7, 0.05, 0.0});
  const auto outside = cam.project_robot({0.34 + 0.7, 0.2, 0.0});
  CHECK(img.at(static_cast<int>(beyond->x()), static_cast<int>(beyond->y())) == Approx(0.92).margin(1e-6));
  CHECK(img.at(static_cast<int>(inside->x()), static_cast<int>(inside->y())) == Approx(0.6).margin(1e-6));
  CHECK(img.at(static_cast<int>(outside->x()), static_cast<int>(outside->y())) != Approx(0.6).margin(1e-3));
  CHECK(rect.contains(0.34 + 0.7 + 0.049, 0.099));
  CHECK_FALSE(rect.contains(0.34 + 0.7 + 0.051, 0.0));
}

TEST_CASE("Floor edge signed distance is positive while the edge is ahead", "[sim][renderer]") {
  FloorEdge e;
  e.distance_m = 0.5;
  e.angle_rad = 0.0;
  CHECK(e.signed_distance_m({0.34, 0.0}, 0.34) == Approx(0.5));
  CHECK(e.signed_distance_m({0.34 + 0.7, 3.0}, 0.34) == Approx(-0.2));
  e.angle_rad = std::numbers::pi / 2;  // edge line y = 0.5, parallel to the start heading
  CHECK(e.signed_distance_m({5.0, 0.1}, 0.34) == Approx(0.4));
}

TEST_CASE("Pixels above the horizon see the sky", "[sim][renderer]") {
  SceneParams scene;
  scene.camera.vfov_rad = deg_to_rad(60.0);  // the top rows look above the horizon
  scene.sky_reflectance = 0.1f;
  FloorRenderer r(scene, std::make_shared<ConstantSurface>(0.8f));
  const Image img = render(r, {});
  CHECK(img.at(160, 0) == Approx(0.1).margin(1e-6));
  CHECK(img.at(160, img.h - 1) == Approx(0.8).margin(1e-6));
}

TEST_CASE("Sample counts follow the footprint anisotropy", "[sim][renderer]") {
  SceneParams scene;
  FloorRenderer r(scene, std::make_shared<ConstantSurface>(0.5f));
  CHECK(r.samples_per_pixel(239) == 4);   // anisotropy 1.9 at the bottom
  CHECK(r.samples_per_pixel(120) == 6);   // 3.4 in the middle
  CHECK(r.samples_per_pixel(0) == 16);    // capped at the top
  CHECK(r.sample_count() < 9 * 320 * 240);
  scene.quality.samples_u = 9;
  CHECK_THROWS_AS(FloorRenderer(scene, std::make_shared<ConstantSurface>(0.5f)), ConfigError);
  scene.quality = {};
  CHECK_THROWS_AS(FloorRenderer(scene, nullptr), ConfigError);
  FloorEdge bad;
  bad.drop_m = -0.1;
  scene.edge = bad;
  CHECK_THROWS_AS(FloorRenderer(scene, std::make_shared<ConstantSurface>(0.5f)), ConfigError);
}
