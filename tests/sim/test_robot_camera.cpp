// RobotCamera, the closed loop's camera: frames due at the frame rate on the robot's clock,
// rendered from the true pose relative to the start, slots skipped by a loop that fell
// behind, frames the output could not take and those the stall fault withholds, the truth
// rows and the edge crossing.
#include "catch.hpp"

#include "mvnav/error.hpp"
#include "mvnav/sim/procedural.hpp"
#include "mvnav/sim/robot_camera.hpp"

#include <cmath>
#include <memory>

using mvnav::GrayImage;
using mvnav::Pose2;
using mvnav::sim::RobotCamera;
using mvnav::sim::RobotCameraParams;
using mvnav::sim::RobotSample;

namespace {

std::shared_ptr<const mvnav::sim::Surface> carpet() {
  static const auto s = mvnav::sim::make_procedural_surface(mvnav::sim::SurfaceKind::kCarpet, 3, 512);
  return s;
}

RobotCameraParams with_edge(double distance_m) {
  RobotCameraParams p;
  mvnav::sim::FloorEdge e;
  e.distance_m = distance_m;
  p.scene.edge = e;
  return p;
}

RobotSample at(double t_s, double x_m, double vel_m_s = 0.0) { return {t_s, Pose2{x_m, 0.0, 0.0}, vel_m_s, vel_m_s}; }

}  // namespace

TEST_CASE("RobotCamera: a frame per slot on the robot clock, from the true pose", "[sim][robot-camera]") {
  RobotCamera cam(RobotCameraParams{}, carpet(), Pose2{});
  CHECK(cam.next_frame_s() == 0.0);
  const GrayImage* f0 = cam.capture(at(0.0, 0.0), true);
  REQUIRE(f0 != nullptr);
  CHECK(f0->width_px == 320);
  CHECK(f0->height_px == 240);
  const GrayImage still0 = *f0;
  CHECK(cam.capture(at(0.05, 0.0), true) == nullptr);  // not due yet
  CHECK(cam.next_frame_s() == Approx(0.1));
  const GrayImage* f1 = cam.capture(at(0.1, 0.0), true);
  REQUIRE(f1 != nullptr);
  CHECK(f1->pixels == still0.pixels);  // standing still, no noise: the same picture
  const GrayImage* f2 = cam.capture(at(0.2, 0.02, 0.2), true);
  REQUIRE(f2 != nullptr);
  CHECK(f2->pixels != still0.pixels);
  REQUIRE(cam.truth().size() == 3);
  CHECK(cam.truth()[2].frame == 2);
  CHECK(cam.truth()[2].pose.x_m == 0.02);
  CHECK(cam.truth()[2].commanded_vel_m_s == 0.2);
  CHECK(cam.truth()[2].delivered);
  CHECK(std::isnan(cam.truth()[2].edge_m));
  CHECK(cam.stats().delivered == 3);
  CHECK(cam.stats().undelivered == 0);
}

TEST_CASE("RobotCamera: missed slots are skipped, a busy output and the stall fault deliver nothing",
          "[sim][robot-camera]") {
  RobotCameraParams p;
  p.stall_at_s = 1.0;
  p.stall_for_s = 0.3;
  RobotCamera cam(p, carpet(), Pose2{});
  REQUIRE(cam.capture(at(0.0, 0.0), true) != nullptr);
  // The loop fell behind: at 0.55 s the 0.1 s slot is taken, those of 0.2 .. 0.5 s are skipped.
  REQUIRE(cam.capture(at(0.55, 0.0), true) != nullptr);
  CHECK(cam.stats().undelivered == 4);
  CHECK(cam.truth().back().frame == 1);
  CHECK(cam.next_frame_s() == Approx(0.6));
  CHECK(cam.capture(at(0.6, 0.0), false) == nullptr);  // the output is still writing the last one
  CHECK_FALSE(cam.truth().back().delivered);
  CHECK(cam.stats().undelivered == 5);
  int withheld = 0;
  for (int k = 7; k <= 15; ++k)
    if (cam.capture(at(k / 10.0, 0.0), true) == nullptr) ++withheld;
  CHECK(withheld == 3);  // 1.0, 1.1 and 1.2 s after the first delivery
  CHECK(cam.stats().withheld == 3);
  CHECK(cam.stats().delivered == 8);
}

TEST_CASE("RobotCamera: the edge distance and its crossing, relative to the start pose", "[sim][robot-camera]") {
  const Pose2 start{2.0, 1.0, 0.0};
  RobotCamera cam(with_edge(0.5), carpet(), start);
  CHECK(cam.has_edge());
  CHECK(cam.local(Pose2{2.1, 1.0, 0.0}).x_m == Approx(0.1));
  REQUIRE(cam.capture({0.0, Pose2{2.0, 1.0, 0.0}, 0.0, 0.0}, true) != nullptr);
  CHECK(cam.truth().back().edge_m == Approx(0.5));
  CHECK(cam.edge_distance_m(Pose2{0.2, 0.0, 0.0}) == Approx(0.3));
  (void)cam.capture({0.05, Pose2{2.4, 1.0, 0.0}, 0.2, 0.2}, true);
  CHECK_FALSE(cam.stats().crossed);
  (void)cam.capture({0.07, Pose2{2.6, 1.0, 0.0}, 0.2, 0.2}, true);  // between frames: still tracked
  CHECK(cam.stats().crossed);
  CHECK(cam.truth().size() == 1);
}

TEST_CASE("RobotCamera: invalid parameters are refused", "[sim][robot-camera]") {
  RobotCameraParams p;
  p.frame_rate_hz = 0.0;
  CHECK_THROWS_AS(p.validate(), mvnav::ConfigError);
  p = {};
  p.stall_for_s = -1.0;
  CHECK_THROWS_AS(p.validate(), mvnav::ConfigError);
  p = {};
  p.sensor.noise_sigma_levels = 100.0;
  CHECK_THROWS_AS(RobotCamera(p, carpet(), Pose2{}), mvnav::ConfigError);
  CHECK_THROWS_AS(RobotCamera(RobotCameraParams{}, nullptr, Pose2{}), mvnav::ConfigError);
}
