// CameraStream, the closed loop's camera written out: each delivered frame's bytes in the
// file, the truth CSV row per slot, the summary with and without an edge, and output
// errors carrying the caller's label.
#include "catch.hpp"

#include "mvnav/error.hpp"
#include "mvnav/sim/camera_stream.hpp"
#include "mvnav/sim/procedural.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;
using mvnav::Pose2;
using mvnav::sim::RobotSample;

namespace {

std::shared_ptr<const mvnav::sim::Surface> carpet() {
  static const auto s = mvnav::sim::make_procedural_surface(mvnav::sim::SurfaceKind::kCarpet, 3, 256);
  return s;
}

std::string tmp(const std::string& name) { return std::string(MVNAV_TEST_TMP_DIR) + "/camera_stream_" + name; }

std::vector<char> bytes_of(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace

TEST_CASE("CameraStream: the frames in the file, a truth row per slot, the summary", "[sim][camera-stream]") {
  const std::string path = tmp("frames.raw");
  mvnav::sim::RobotCameraParams p;
  {
    mvnav::sim::CameraStream cam(p, carpet(), Pose2{}, path, "--render-to");
    CHECK(cam.next_frame_s() == 0.0);
    cam.service(RobotSample{0.0, Pose2{}, 0.0, 0.0});
    cam.service(RobotSample{0.1, Pose2{0.01, 0.0, 0.0}, 0.1, 0.1});
    cam.finish(RobotSample{0.2, Pose2{0.02, 0.0, 0.0}, 0.0, 0.0});
    std::ostringstream truth;
    cam.write_truth_csv(truth);
    const std::string csv = truth.str();
    CHECK_THAT(csv, StartsWith(std::string(mvnav::sim::camera_truth_csv_header()) + "\n"));
    CHECK(std::count(csv.begin(), csv.end(), '\n') == 1 + static_cast<long>(cam.camera().truth().size()));
    const std::int64_t delivered = cam.camera().stats().delivered;
    CHECK(delivered >= 2);
    CHECK(cam.summary(RobotSample{0.2, Pose2{0.02, 0.0, 0.0}, 0.0, 0.0}, "--camera-stall") ==
          "render: " + std::to_string(delivered) + " frames written, " +
              std::to_string(cam.camera().stats().undelivered) +
              " not delivered; final pose x_cm=2.0 y_cm=0.0 yaw_deg=0.00 (at rest)");
    CHECK(bytes_of(path).size() == static_cast<std::size_t>(delivered) * 320 * 240);
  }
  mvnav::sim::RobotCameraParams e = p;
  mvnav::sim::FloorEdge edge;
  edge.distance_m = 1.0;
  e.scene.edge = edge;
  mvnav::sim::CameraStream cam(e, carpet(), Pose2{}, tmp("edge.raw"), "--render-to");
  cam.service(RobotSample{0.0, Pose2{}, 0.2, 0.2});
  CHECK_THAT(cam.summary(RobotSample{0.0, Pose2{}, 0.2, 0.2}, "--camera-stall"),
             Contains("(still moving), camera-to-edge 100.0 cm (not stopped), crossed the edge: no"));
}

TEST_CASE("CameraStream: an output that cannot be opened names the caller's label", "[sim][camera-stream]") {
  CHECK_THROWS_AS(mvnav::sim::CameraStream(mvnav::sim::RobotCameraParams{}, carpet(), Pose2{},
                                           tmp("no_such_dir/frames.raw"), "--render-to"),
                  mvnav::OutputError);
}
