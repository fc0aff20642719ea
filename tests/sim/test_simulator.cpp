#include "catch.hpp"

#include "mvnav/error.hpp"
#include "mvnav/sim/procedural.hpp"
#include "mvnav/sim/simulator.hpp"

#include <cmath>
#include <numbers>

using namespace mvnav;
using namespace mvnav::sim;

namespace {
std::shared_ptr<const Surface> small_carpet() { return make_procedural_surface(SurfaceKind::kCarpet, 3, 256); }

double high_frequency_energy(const GrayImage& img) {
  double e = 0.0;
  for (int v = 120; v < img.height_px; ++v)
    for (int u = 1; u < img.width_px; ++u) e += std::pow(double(img.at(u, v)) - img.at(u - 1, v), 2);
  return e;
}
}  // namespace

TEST_CASE("Simulator truth follows the trajectory at frame times", "[sim][simulator]") {
  SimParams p;
  const Trajectory tr({{0.1, 0.0, 1.0}, {0.0, std::numbers::pi / 2, 1.0}}, 0.5, 0.5);
  Simulator sim(p, tr, small_carpet());
  CHECK(sim.frame_count() == 31);
  CHECK(sim.frame_time_s(7) == Approx(0.7));
  const FrameTruth t5 = sim.truth(5);
  CHECK(t5.pose == Pose2{});
  CHECK(t5.velocity.v_m_s == 0.1);
  CHECK(sim.truth(10).pose.x_m == Approx(0.05));
  CHECK(sim.truth(30).pose.x_m == Approx(0.1));
  CHECK(sim.truth(30).pose.yaw_rad == Approx(std::numbers::pi / 2));
  CHECK_FALSE(sim.truth(3).edge_distance_m.has_value());
}

TEST_CASE("Truth CSV rows carry centimetres and degrees, with the edge distance when there is an edge",
          "[sim][simulator]") {
  CHECK(truth_csv_header(false) == "frame,time_s,x_cm,y_cm,yaw_deg");
  CHECK(truth_csv_header(true) == "frame,time_s,x_cm,y_cm,yaw_deg,edge_dist_cm");
  FrameTruth t;
  t.frame = 12;
  t.time_s = 1.2;
  t.pose = {0.123456789, -1e-12, std::numbers::pi};
  CHECK(format_truth_row(t, false) == "12,1.200000,12.345679,0.000000,180.000000");
  t.edge_distance_m = 0.5;
  CHECK(format_truth_row(t, true) == "12,1.200000,12.345679,0.000000,180.000000,50.000000");
}

TEST_CASE("Edge distance shrinks as the robot drives toward the edge", "[sim][simulator]") {
  SimParams p;
  FloorEdge e;
  e.distance_m = 0.6;
  e.kind = EdgeKind::kPaper;
  p.scene.edge = e;
  const Trajectory tr({{0.2, 0.0, 2.0}}, 0.5, 0.0);
  Simulator sim(p, tr, small_carpet());
  CHECK(*sim.truth(0).edge_distance_m == Approx(0.6));
  CHECK(*sim.truth(15).edge_distance_m == Approx(0.4));
  CHECK(*sim.truth(25).edge_distance_m == Approx(0.2));
  // An edge at 40 degrees is met 40 degrees from the perpendicular.
  e.angle_rad = 40.0 * std::numbers::pi / 180.0;
  p.scene.edge = e;
  Simulator slanted(p, tr, small_carpet());
  CHECK(*slanted.truth(15).edge_distance_m == Approx(0.6 - 0.2 * std::cos(e.angle_rad)));
}

TEST_CASE("Frames are deterministic, independent of the order they are rendered in", "[sim][simulator]") {
  SimParams p;
  p.sensor.noise_sigma_levels = 2.0;
  p.sensor.flicker_amplitude = 0.05;
  p.seed = 42;
  const Trajectory tr({{0.1, 0.2, 1.0}}, 0.0, 0.0);
  Simulator a(p, tr, small_carpet());
  Simulator b(p, tr, small_carpet());
  GrayImage a3, a7, b7, b3;
  a.render(3, a3);
  a.render(7, a7);
  b.render(7, b7);
  b.render(3, b3);
  CHECK(a3.pixels == b3.pixels);
  CHECK(a7.pixels == b7.pixels);
  CHECK(a3.pixels != a7.pixels);
  p.seed = 43;
  Simulator c(p, tr, small_carpet());
  GrayImage c3;
  c.render(3, c3);
  CHECK(c3.pixels != a3.pixels);
}

TEST_CASE("Motion blur averages the poses over the exposure and smooths the image", "[sim][simulator]") {
  SimParams p;
  const Trajectory tr({{0.3, 0.0, 1.0}}, 0.0, 0.0);
  Simulator sharp(p, tr, small_carpet());
  p.sensor.exposure_fraction = 1.0;
  p.sensor.blur_subframes = 4;
  Simulator blurred(p, tr, small_carpet());
  std::vector<float> r;
  blurred.render_reflectance(5, r);
  // By hand: the mean of the four sub-frame poses' renders.
  std::vector<float> sum(r.size(), 0.0f), one;
  for (const double dt : {-0.0375, -0.0125, 0.0125, 0.0375}) {
    sharp.renderer().render(tr.pose_at(0.5 + dt), one);
    for (std::size_t k = 0; k < one.size(); ++k) sum[k] += 0.25f * one[k];
  }
  for (std::size_t k = 0; k < r.size(); k += 97) CHECK(r[k] == Approx(sum[k]).margin(1e-5));
  GrayImage a, b;
  sharp.render(5, a);
  blurred.render(5, b);
  CHECK(high_frequency_energy(b) < 0.8 * high_frequency_energy(a));
  // Standing still, blur changes nothing.
  GrayImage s0, b0;
  sharp.render(0, s0);
  const Trajectory still({}, 1.0, 0.0);
  Simulator blurred_still(p, still, small_carpet());
  Simulator sharp_still(SimParams{}, still, small_carpet());
  blurred_still.render(0, b0);
  sharp_still.render(0, s0);
  CHECK(b0.pixels == s0.pixels);
}

TEST_CASE("Simulator refuses bad parameters", "[sim][simulator]") {
  SimParams p;
  p.frame_rate_hz = 0.0;
  CHECK_THROWS_AS(Simulator(p, Trajectory(), small_carpet()), ConfigError);
  p = {};
  p.scene.camera.height_m = -1.0;
  CHECK_THROWS_AS(Simulator(p, Trajectory(), small_carpet()), ConfigError);
  CHECK_THROWS_AS(Simulator(SimParams{}, Trajectory(), nullptr), ConfigError);
}
