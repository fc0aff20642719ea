// The renderer checked against the analytic camera model (CameraModel::project_robot), not
// against itself: where a floor point appears, where a floor edge appears, what lies
// beyond it, and how the floor under each macroblock moves for a pure forward and a pure
// turn step. Motion is measured on the rendered images two ways:
// - a dot under every macroblock centre (sized to a few pixels, so its image is band-
//   limited): its image centroid in both frames against the perspective-exact centroid
//   integrated through project_robot. This is precise to a few hundredths of a pixel;
// - block matching (homography Lucas-Kanade) of every 16x16 macroblock on a textured
//   floor, as an encoder sees it. On texture this is limited to a few hundredths to a
//   tenth of a pixel by the sensor itself: box pixels alias detail finer than two pixels
//   (as a real sensor does), and the result does not change with the supersampling rate.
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

/// Gaussian dots on a uniform background, filtered analytically: a box of width D has
/// variance D^2/12, and a Gaussian blurred by it stays close to a Gaussian. Each dot is
/// elliptical, with its own axes (sigma_a along angle, sigma_b across).
class DotSurface final : public Surface {
 public:
  struct Dot {
    Eigen::Vector2d centre;
    double sigma_a, sigma_b, angle;
  };
  DotSurface(double x_m, double y_m, double sigma_m) : dots_{{{x_m, y_m}, sigma_m, sigma_m, 0.0}} {}
  explicit DotSurface(std::vector<Dot> dots) : dots_(std::move(dots)) {}
  [[nodiscard]] float sample(float x, float y, float footprint) const override {
    const double var = static_cast<double>(footprint) * footprint / 12.0;
    double v = kBackground;
    for (const Dot& d : dots_) {
      const double dx = x - d.centre.x(), dy = y - d.centre.y();
      const double r_max = 6.0 * std::max(d.sigma_a, d.sigma_b);
      if (dx * dx + dy * dy > r_max * r_max) continue;
      const double c = std::cos(d.angle), s = std::sin(d.angle);
      const double a = c * dx + s * dy, b = -s * dx + c * dy;
      const double va = d.sigma_a * d.sigma_a + var, vb = d.sigma_b * d.sigma_b + var;
      v += kPeak * d.sigma_a * d.sigma_b / std::sqrt(va * vb) * std::exp(-0.5 * (a * a / va + b * b / vb));
    }
    return static_cast<float>(v);
  }
  [[nodiscard]] const std::vector<Dot>& dots() const { return dots_; }
  static constexpr double kBackground = 0.2;
  static constexpr double kPeak = 0.6;

 private:
  std::vector<Dot> dots_;
};

/// The image centroid of a dot seen from `pose` as the camera model predicts it: the dot's
/// reflectance integrated over the floor, each floor point placed by project_robot and
/// weighted by the image area it covers (|det d(u,v)/d(x,y)|). Exact perspective, no
/// renderer involved.
Eigen::Vector2d expected_centroid(const CameraModel& cam, const Pose2& pose, const DotSurface::Dot& d,
                                  double plane_z = 0.0) {
  const Pose2 inv = pose.inverse();
  auto proj = [&](const Eigen::Vector2d& w) {
    const Eigen::Vector2d r = inv.transform(w);
    return *cam.project_robot({r.x(), r.y(), plane_z});
  };
  const int n = 60;
  const double c = std::cos(d.angle), s = std::sin(d.angle);
  const Eigen::Vector2d ea(c, s), eb(-s, c);
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  double wsum = 0.0;
  for (int j = -n; j <= n; ++j)
    for (int i = -n; i <= n; ++i) {
      const double a = 5.0 * d.sigma_a * i / n, b = 5.0 * d.sigma_b * j / n;
      const Eigen::Vector2d w = d.centre + a * ea + b * eb;
      const double g = std::exp(-0.5 * (a * a / (d.sigma_a * d.sigma_a) + b * b / (d.sigma_b * d.sigma_b)));
      const double h = 1e-5;
      const Eigen::Vector2d du = (proj(w + Eigen::Vector2d(h, 0)) - proj(w - Eigen::Vector2d(h, 0))) / (2 * h);
      const Eigen::Vector2d dv = (proj(w + Eigen::Vector2d(0, h)) - proj(w - Eigen::Vector2d(0, h))) / (2 * h);
      const double area = std::abs(du.x() * dv.y() - du.y() * dv.x());
      sum += g * area * proj(w);
      wsum += g * area;
    }
  return sum / wsum;
}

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

/// A dot at robot-frame point (x, y) on the plane z = plane_z seen from `pose`, sized to
/// about `px` pixels (standard deviation) in the image either way.
DotSurface::Dot make_dot(const CameraModel& cam, const Pose2& pose, const Eigen::Vector2d& p_robot, double plane_z,
                         double px) {
  const Eigen::Vector2d c = *cam.project_robot({p_robot.x(), p_robot.y(), plane_z});
  auto on_plane = [&](const Eigen::Vector2d& q) { return cam.intersect_plane_robot(q, plane_z)->head<2>().eval(); };
  const Eigen::Vector2d fu = on_plane(c + Eigen::Vector2d(0.5, 0)) - on_plane(c - Eigen::Vector2d(0.5, 0));
  const Eigen::Vector2d fv = on_plane(c + Eigen::Vector2d(0, 0.5)) - on_plane(c - Eigen::Vector2d(0, 0.5));
  DotSurface::Dot d;
  d.centre = pose.transform(p_robot);
  d.sigma_a = px * fv.norm();
  d.sigma_b = px * fu.norm();
  d.angle = pose.yaw_rad + std::atan2(fv.y(), fv.x());
  return d;
}

/// Where the content of `a` around block centre `c` (16x16 block) went in `b`. The floor
/// is a plane, so frame-to-frame image motion is exactly a homography: Gauss-Newton on
/// b(W(x)) = a(x), W(r) = c + (t + (I + A) r) / (1 + g . r), r = x - c, started from an
/// integer SSD search within +-3 px of `start`. Returns t, the displacement of c.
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
  Eigen::Vector2d g0 = Eigen::Vector2d::Zero();
  for (int it = 0; it < 50; ++it) {
    Eigen::Matrix<double, 8, 8> H = Eigen::Matrix<double, 8, 8>::Zero();
    Eigen::Matrix<double, 8, 1> g = Eigen::Matrix<double, 8, 1>::Zero();
    for (const auto& p : pts) {
      const Eigen::Vector2d r = p - c;
      const Eigen::Vector2d num = t + (Eigen::Matrix2d::Identity() + A) * r;
      const double den = 1.0 + g0.dot(r);
      const Eigen::Vector2d q = c + num / den;
      const double e = b.cubic(q.x(), q.y()) - ref(p);
      const Eigen::Vector2d grad(0.5 * (b.cubic(q.x() + 1, q.y()) - b.cubic(q.x() - 1, q.y())),
                                 0.5 * (b.cubic(q.x(), q.y() + 1) - b.cubic(q.x(), q.y() - 1)));
      Eigen::Matrix<double, 2, 8> dw;
      const double d2 = den * den;
      dw << 1 / den, 0, r.x() / den, r.y() / den, 0, 0, -num.x() * r.x() / d2, -num.x() * r.y() / d2,  //
          0, 1 / den, 0, 0, r.x() / den, r.y() / den, -num.y() * r.x() / d2, -num.y() * r.y() / d2;
      const Eigen::Matrix<double, 8, 1> jac = (grad.transpose() * dw).transpose();
      H += jac * jac.transpose();
      g += jac * e;
    }
    const Eigen::Matrix<double, 8, 1> step = H.ldlt().solve(-g);
    t += step.head<2>();
    A(0, 0) += step(2);
    A(0, 1) += step(3);
    A(1, 0) += step(4);
    A(1, 1) += step(5);
    g0 += step.tail<2>();
    if (step.head<2>().norm() < 1e-6) break;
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
  double max_err = 0.0;          ///< whole frame
  double mean_err = 0.0;
  double max_err_lower = 0.0;    ///< lower half (the evaluated area of the odometry)
  double mean_err_lower = 0.0;
  double max_motion = 0.0;
};

/// Block-matches every 16x16 macroblock between the renders at pose0 and pose1 and compares
/// with the camera model's prediction for the block centre.
MotionStats check_block_motion(FloorRenderer& r, const Pose2& pose0, const Pose2& pose1) {
  const Image a = render(r, pose0);
  const Image b = render(r, pose1);
  const CameraModel& cam = r.camera();
  MotionStats st;
  int lower = 0;
  for (int my = 0; my < a.h / 16; ++my)
    for (int mx = 0; mx < a.w / 16; ++mx) {
      const Eigen::Vector2d c(mx * 16 + 8, my * 16 + 8);
      const auto pred = predict(cam, pose0, pose1, c);
      if (!pred) continue;
      // The block must stay inside the next frame (with room for the interpolation).
      if (pred->x() < 11 || pred->x() > a.w - 11 || pred->y() < 11 || pred->y() > a.h - 11) continue;
      const Eigen::Vector2d d = *pred - c;
      const auto t = track_block(a, b, c, d);
      REQUIRE(t);
      const double e = (*t - d).norm();
      ++st.blocks;
      st.mean_err += e;
      st.max_err = std::max(st.max_err, e);
      if (c.y() > a.h / 2) {
        ++lower;
        st.mean_err_lower += e;
        st.max_err_lower = std::max(st.max_err_lower, e);
      }
      st.max_motion = std::max(st.max_motion, d.norm());
    }
  st.mean_err /= std::max(1, st.blocks);
  st.mean_err_lower /= std::max(1, lower);
  return st;
}

/// One dot under every macroblock centre (as seen from pose0), each a few pixels wide in
/// the image; checks every dot's image centroid at pose0 and pose1 against the camera
/// model and the frame-to-frame motion of the floor under each block centre. Dots are
/// rendered in 9 interleaved groups so that they never overlap.
void check_dot_motion(const SceneParams& scene, const Pose2& pose0, const Pose2& pose1, double tol_px) {
  const CameraModel cam(scene.camera);
  const int mbw = scene.camera.width_px / 16, mbh = scene.camera.height_px / 16;
  double worst = 0.0, worst_motion = 0.0;
  int checked = 0;
  for (int group = 0; group < 9; ++group) {
    std::vector<DotSurface::Dot> dots;
    std::vector<Eigen::Vector2d> centres;
    for (int my = group / 3; my < mbh; my += 3)
      for (int mx = group % 3; mx < mbw; mx += 3) {
        const Eigen::Vector2d c(mx * 16 + 8, my * 16 + 8);
        const auto f = cam.floor_point_robot(c);
        if (!f) continue;
        // Floor extent of one pixel across (b) and down (a) the image at c.
        const Eigen::Vector2d fu = *cam.floor_point_robot(c + Eigen::Vector2d(0.5, 0)) -
                                   *cam.floor_point_robot(c - Eigen::Vector2d(0.5, 0));
        const Eigen::Vector2d fv = *cam.floor_point_robot(c + Eigen::Vector2d(0, 0.5)) -
                                   *cam.floor_point_robot(c - Eigen::Vector2d(0, 0.5));
        DotSurface::Dot d;
        d.centre = pose0.transform(*f);
        d.sigma_a = 1.8 * fv.norm();  // about 1.8 px in the image either way
        d.sigma_b = 1.8 * fu.norm();
        d.angle = pose0.yaw_rad + std::atan2(fv.y(), fv.x());
        dots.push_back(d);
        centres.push_back(c);
      }
    const auto surface = std::make_shared<DotSurface>(dots);
    FloorRenderer r(scene, surface);
    const Image a = render(r, pose0);
    const Image b = render(r, pose1);
    for (std::size_t k = 0; k < dots.size(); ++k) {
      const Eigen::Vector2d e0 = expected_centroid(cam, pose0, dots[k]);
      const Eigen::Vector2d e1 = expected_centroid(cam, pose1, dots[k]);
      // Whole dot (and the window) inside both frames.
      if (std::min({e0.x(), e1.x(), e0.y(), e1.y()}) < 12 ||
          std::max(e0.x(), e1.x()) > scene.camera.width_px - 12 || std::max(e0.y(), e1.y()) > scene.camera.height_px - 12)
        continue;
      const Eigen::Vector2d g0 = centroid(a, e0, 10);
      const Eigen::Vector2d g1 = centroid(b, e1, 10);
      // The dot's centroid sits where the block centre's floor point projects, up to the
      // perspective asymmetry of the dot (a few hundredths of a pixel).
      INFO("block centre " << centres[k].transpose() << ": expected " << e0.transpose() << " -> " << e1.transpose()
                           << ", rendered " << g0.transpose() << " -> " << g1.transpose());
      CHECK((g0 - e0).norm() < tol_px);
      CHECK((g1 - e1).norm() < tol_px);
      CHECK(((g1 - g0) - (e1 - e0)).norm() < tol_px);
      CHECK((e0 - centres[k]).norm() < 0.35);
      worst = std::max({worst, (g0 - e0).norm(), (g1 - e1).norm()});
      worst_motion = std::max(worst_motion, (e1 - e0).norm());
      ++checked;
    }
  }
  INFO("dots checked " << checked << ", worst error " << worst << " px, largest motion " << worst_motion << " px");
  CHECK(checked > 150);
  CHECK(worst_motion > 4.0);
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
    // A round dot (3 mm): its centroid is the projection of its centre to within the
    // perspective asymmetry; and a dot sized to 1.8 px against the exact centroid.
    const Eigen::Vector2d world = k.pose.transform(k.dot_robot);
    const auto expected = cam.project_robot({k.dot_robot.x(), k.dot_robot.y(), 0.0});
    REQUIRE(expected);
    if (k.dot_robot.x() < 1.5) {
      FloorRenderer r(scene, std::make_shared<DotSurface>(world.x(), world.y(), 0.003));
      const Eigen::Vector2d got = centroid(render(r, k.pose), *expected, 12);
      INFO("dot " << k.dot_robot.transpose() << " expected " << expected->transpose() << " got " << got.transpose());
      CHECK((got - *expected).norm() < 0.05);
    }
    const DotSurface::Dot dot = make_dot(cam, k.pose, k.dot_robot, 0.0, 1.8);
    FloorRenderer r(scene, std::make_shared<DotSurface>(std::vector<DotSurface::Dot>{dot}));
    const Eigen::Vector2d exact = expected_centroid(cam, k.pose, dot);
    const Eigen::Vector2d got = centroid(render(r, k.pose), exact, 10);
    INFO("dot " << k.dot_robot.transpose() << " exact centroid " << exact.transpose() << " got " << got.transpose());
    CHECK((got - exact).norm() < 0.01);
    CHECK((exact - *expected).norm() < 0.35);
  }
}

TEST_CASE("A pure forward step moves the floor under each macroblock as the geometry predicts",
          "[sim][renderer]") {
  SceneParams scene;
  const Pose2 p0{0.1, 0.05, 0.0};
  const Pose2 p1 = integrate_arc(p0, 0.15, 0.0, 0.1);  // 15 cm/s at 10 fps
  SECTION("a dot under each macroblock centre") { check_dot_motion(scene, p0, p1, 0.01); }
  SECTION("block matching on a textured floor") {
    FloorRenderer r(scene, make_procedural_surface(SurfaceKind::kGlossy, 5, 512));
    const MotionStats st = check_block_motion(r, p0, p1);
    INFO("blocks " << st.blocks << ", error mean " << st.mean_err << " max " << st.max_err << "; lower half mean "
                   << st.mean_err_lower << " max " << st.max_err_lower);
    CHECK(st.blocks > 200);
    CHECK(st.max_motion > 4.0);
    CHECK(st.mean_err_lower < 0.05);
    CHECK(st.max_err_lower < 0.12);
    CHECK(st.mean_err < 0.06);
    CHECK(st.max_err < 0.4);
  }
}

TEST_CASE("A pure turn moves the floor under each macroblock as the geometry predicts", "[sim][renderer]") {
  SceneParams scene;
  const Pose2 p0{-0.2, 0.3, 0.5};
  const Pose2 p1 = integrate_arc(p0, 0.0, 10.0 * std::numbers::pi / 180.0, 0.1);  // 10 deg/s at 10 fps
  SECTION("a dot under each macroblock centre") { check_dot_motion(scene, p0, p1, 0.01); }
  SECTION("block matching on a textured floor") {
    FloorRenderer r(scene, make_procedural_surface(SurfaceKind::kGlossy, 6, 512));
    const MotionStats st = check_block_motion(r, p0, p1);
    INFO("blocks " << st.blocks << ", error mean " << st.mean_err << " max " << st.max_err << "; lower half mean "
                   << st.mean_err_lower << " max " << st.max_err_lower);
    CHECK(st.blocks > 200);
    CHECK(st.max_motion > 8.0);
    CHECK(st.mean_err_lower < 0.05);
    CHECK(st.max_err_lower < 0.12);
    CHECK(st.mean_err < 0.06);
    CHECK(st.max_err < 0.4);
  }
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
  // Rays that pass over the edge (camera 0.31 m up, edge 0.8 m out) land on the lower
  // floor 0.25 m down beyond 0.8 (0.31 + 0.25) / 0.31 = 1.445 m from the camera's foot.
  // A dot there lies on the lower floor (z = -drop) ...
  const Eigen::Vector3d low(0.34 + 1.8, -0.05, -0.25);
  {
    const DotSurface::Dot dot = make_dot(cam, {}, low.head<2>(), low.z(), 1.8);
    FloorRenderer r(scene, std::make_shared<DotSurface>(std::vector<DotSurface::Dot>{dot}));
    const Image img = render(r, {});
    const Eigen::Vector2d exact = expected_centroid(cam, {}, dot, low.z());
    const Eigen::Vector2d got = centroid(img, exact, 10);
    INFO("expected " << exact.transpose() << " got " << got.transpose());
    CHECK((got - exact).norm() < 0.01);
    CHECK((exact - *cam.project_robot(low)).norm() < 0.1);
    // ... and is not where the same floor point would be at z = 0.
    CHECK((got - *cam.project_robot({low.x(), low.y(), 0.0})).norm() > 10.0);
  }
  // A dot on the lower floor closer than 1.445 m is hidden under the edge: where it would
  // project, the upper floor is seen.
  {
    const Eigen::Vector3d hidden(0.34 + 1.2, 0.0, -0.25);
    const DotSurface::Dot dot = make_dot(cam, {}, hidden.head<2>(), hidden.z(), 1.8);
    FloorRenderer r(scene, std::make_shared<DotSurface>(std::vector<DotSurface::Dot>{dot}));
    const Image img = render(r, {});
    const Eigen::Vector2d at = *cam.project_robot(hidden);
    CHECK(img.at(static_cast<int>(at.x()), static_cast<int>(at.y())) == Approx(DotSurface::kBackground).margin(1e-6));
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
