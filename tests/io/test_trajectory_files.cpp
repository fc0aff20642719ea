// Trajectory files (CSV, TUM) of an odometry run's rows, and the simulator's truth CSV.
#include "catch.hpp"

#include "mvnav/error.hpp"
#include "mvnav/io/trajectory_writer.hpp"
#include "mvnav/io/truth_csv.hpp"

#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>

namespace {

mvnav::OdometryRow sample_row() {
  mvnav::OdometryRow r;
  r.frame = 12;
  r.time_s = 1.2;
  r.type = mvnav::PictureType::kP;
  r.motion = mvnav::MotionClass::kForward;
  r.valid_blocks = 57;
  r.step_m = 0.0125;
  r.step_rad = std::numbers::pi / 180.0;
  r.distance_m = 0.5;
  r.angle_rad = -std::numbers::pi / 18.0;
  r.pose = mvnav::Pose2{0.25, -0.5, std::numbers::pi / 2};
  return r;
}

std::string write_file(const std::string& name, const std::string& text) {
  const std::string path = std::string(MVNAV_TEST_TMP_DIR) + "/" + name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

}  // namespace

TEST_CASE("trajectory writer: CSV in cm and degrees, one line per row", "[io][trajectory]") {
  std::ostringstream out;
  mvnav::io::TrajectoryWriter w(out, mvnav::io::TrajectoryFormat::kCsv);
  w.write(sample_row());
  CHECK(out.str() ==
        "frame,time_s,type,motion,valid_blocks,step_cm,step_deg,distance_cm,angle_deg,x_cm,y_cm,yaw_deg\n"
        "12,1.200000,P,FORWARD,57,1.2500,1.0000,50.0000,-10.0000,25.0000,-50.0000,90.0000\n");
}

TEST_CASE("trajectory writer: TUM in s and m with the yaw as a quaternion", "[io][trajectory]") {
  std::string line;
  mvnav::io::append_trajectory_line(line, sample_row(), mvnav::io::TrajectoryFormat::kTum);
  CHECK(line == "1.200000 0.250000 -0.500000 0 0 0 0.707106781 0.707106781\n");
  CHECK(std::string(mvnav::io::trajectory_header(mvnav::io::TrajectoryFormat::kTum)).rfind("# timestamp", 0) == 0);
}

TEST_CASE("truth CSV: columns by name, cm and degrees to m and rad", "[io][truth]") {
  const std::string path =
      write_file("truth_ok.csv", "frame,time_s,x_cm,y_cm,yaw_deg,edge_dist_cm\r\n0,0,0,0,0,50\n\n5,0.5,10,-2,90,40\n");
  const auto rows = mvnav::io::read_truth_csv(path);
  REQUIRE(rows.size() == 2);
  CHECK(rows[1].frame == 5);
  CHECK(rows[1].time_s == 0.5);
  CHECK(rows[1].pose.x_m == Approx(0.1));
  CHECK(rows[1].pose.y_m == Approx(-0.02));
  CHECK(rows[1].pose.yaw_rad == Approx(std::numbers::pi / 2));
}

TEST_CASE("truth CSV: bad files are refused naming the file, line and column", "[io][truth]") {
  using Catch::Contains;
  CHECK_THROWS_AS(mvnav::io::read_truth_csv(std::string(MVNAV_TEST_TMP_DIR) + "/no_such_truth.csv"), mvnav::IoError);
  CHECK_THROWS_WITH(mvnav::io::read_truth_csv(write_file("truth_noyaw.csv", "frame,time_s,x_cm,y_cm\n0,0,0,0\n")),
                    Contains("truth_noyaw.csv':1: no column 'yaw_deg'"));
  CHECK_THROWS_WITH(
      mvnav::io::read_truth_csv(write_file("truth_nan.csv", "frame,time_s,x_cm,y_cm,yaw_deg\n0,0,abc,0,0\n")),
      Contains("truth_nan.csv':2: column 'x_cm': expected a finite number, got 'abc'"));
  CHECK_THROWS_WITH(
      mvnav::io::read_truth_csv(write_file("truth_order.csv", "frame,time_s,x_cm,y_cm,yaw_deg\n3,0,0,0,0\n2,0,0,0,0\n")),
      Contains("truth_order.csv':3: frame 2 does not follow frame 3"));
  CHECK_THROWS_WITH(mvnav::io::read_truth_csv(write_file("truth_empty.csv", "frame,time_s,x_cm,y_cm,yaw_deg\n")),
                    Contains("holds a header but no rows"));
}

TEST_CASE("trajectory format by name: csv, tum, kitti, another name refused", "[io][trajectory]") {
  CHECK(mvnav::io::trajectory_format("csv") == mvnav::io::TrajectoryFormat::kCsv);
  CHECK(mvnav::io::trajectory_format("tum") == mvnav::io::TrajectoryFormat::kTum);
  CHECK(mvnav::io::trajectory_format("kitti") == mvnav::io::TrajectoryFormat::kKitti);
  CHECK_THROWS_AS(mvnav::io::trajectory_format("xml"), mvnav::ConfigError);
}
