// Batch runs (mvnav/io/batch.hpp) and the KITTI trajectory format.
#include "catch.hpp"

#include "mvnav/error.hpp"
#include "mvnav/io/batch.hpp"
#include "mvnav/io/trajectory_writer.hpp"

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

std::vector<mvnav::OdometryRow> straight_rows(int n, double step_m) {
  std::vector<mvnav::OdometryRow> rows;
  for (int i = 0; i < n; ++i) {
    mvnav::OdometryRow r;
    r.frame = i;
    r.pose = mvnav::Pose2{i * step_m, 0.0, 0.0};
    rows.push_back(r);
  }
  return rows;
}

std::vector<mvnav::io::TruthRow> straight_truth(int n, double step_m) {
  std::vector<mvnav::io::TruthRow> truth;
  for (int i = 0; i < n; ++i) truth.push_back({i, 0.1 * i, mvnav::Pose2{i * step_m, 0.0, 0.0}});
  return truth;
}

}  // namespace

TEST_CASE("batch: run_jobs runs every index once on any number of threads", "[io][batch]") {
  for (const int jobs : {1, 2, 3, 16}) {
    std::vector<std::atomic<int>> hits(37);
    std::atomic<int> done{0};
    mvnav::io::run_jobs(jobs, hits.size(), [&](std::size_t i) { ++hits[i]; }, [&](std::size_t) { ++done; });
    for (const auto& h : hits) REQUIRE(h == 1);
    REQUIRE(done == 37);
  }
  REQUIRE_NOTHROW(mvnav::io::run_jobs(2, 0, [](std::size_t) { FAIL("no job to run"); }));
  REQUIRE_THROWS_AS(mvnav::io::run_jobs(0, 3, [](std::size_t) {}), mvnav::ConfigError);
}

TEST_CASE("batch: a job that throws does not stop the others, the first error comes back", "[io][batch]") {
  std::vector<std::atomic<int>> hits(10);
  try {
    mvnav::io::run_jobs(2, hits.size(), [&](std::size_t i) {
      ++hits[i];
      if (i == 3 || i == 7) throw std::runtime_error("job " + std::to_string(i));
    });
    FAIL("expected the job's error");
  } catch (const std::runtime_error& e) {
    REQUIRE(std::string(e.what()) == "job 3");
  }
  for (const auto& h : hits) REQUIRE(h == 1);
}

TEST_CASE("batch: the truth file is NAME_truth.csv next to the video", "[io][batch]") {
  const std::filesystem::path dir = std::filesystem::path(MVNAV_TEST_TMP_DIR) / "batch_truth";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "run7_truth.csv") << "frame,time_s,x_cm,y_cm,yaw_deg\n0,0,0,0,0\n";
  REQUIRE(mvnav::io::truth_file_next_to(dir / "run7.mp4") == dir / "run7_truth.csv");
  REQUIRE_FALSE(mvnav::io::truth_file_next_to(dir / "run8.mp4").has_value());
}

TEST_CASE("batch: APE and RPE of a path against its truth", "[io][batch]") {
  const auto truth = straight_truth(21, 0.01);  // 20 cm straight
  const auto exact = mvnav::io::score_against_truth(straight_rows(21, 0.01), truth, "t.csv");
  REQUIRE(exact.poses == 21);
  REQUIRE(exact.ape_rmse_m == Approx(0.0).margin(1e-12));
  REQUIRE(exact.rpe_mean_pct == Approx(0.0).margin(1e-9));
  // 2 % long: pose i is 0.2 mm * i off; APE max 4 mm at the end, RPE 2 % of every segment.
  const auto longer = mvnav::io::score_against_truth(straight_rows(21, 0.0102), truth, "t.csv");
  REQUIRE(longer.ape_max_m == Approx(0.004).epsilon(1e-9));
  double sq = 0.0;
  for (int i = 0; i < 21; ++i) sq += (0.0002 * i) * (0.0002 * i);
  REQUIRE(longer.ape_rmse_m == Approx(std::sqrt(sq / 21)).epsilon(1e-9));
  REQUIRE(longer.rpe_mean_pct == Approx(2.0).epsilon(1e-6));
  // Rows matched by frame index: a truth without the run's frames is an error naming it.
  auto shifted = straight_truth(21, 0.01);
  for (auto& t : shifted) t.frame += 100;
  REQUIRE_THROWS_WITH(mvnav::io::score_against_truth(straight_rows(21, 0.01), shifted, "far_truth.csv"),
                      Catch::Contains("far_truth.csv") && Catch::Contains("0 of the run's 21 frames"));
}

TEST_CASE("batch: the summary as CSV and Markdown", "[io][batch]") {
  std::vector<mvnav::io::BatchEntry> e(2);
  e[0].file = "a.mp4";
  e[0].frames = 77;
  e[0].distance_m = 0.9997;
  e[0].turn_rad = std::numbers::pi / 2;
  e[0].end_pose = {0.5, -0.25, std::numbers::pi};
  e[0].score = mvnav::io::TruthScore{77, 0.00123, 0.002, 0.5, 1.25};
  e[1].file = "b, \"bad\".mp4";
  e[1].error = "cannot open 'b.mp4': No such file";
  const std::string csv = mvnav::io::batch_summary_csv(e);
  REQUIRE(csv ==
          "file,frames,distance_cm,angle_deg,x_cm,y_cm,yaw_deg,ape_rmse_cm,ape_max_cm,rpe_pct,rpe_deg_per_m,error\n"
          "a.mp4,77,99.97,90.00,50.00,-25.00,180.00,0.123,0.200,0.500,1.250,\n"
          "\"b, \"\"bad\"\".mp4\",,,,,,,,,,,cannot open 'b.mp4': No such file\n");
  const std::string md = mvnav::io::batch_summary_markdown(e);
  REQUIRE(md.rfind("| file | frames | distance_cm |", 0) == 0);
  REQUIRE(md.find("| a.mp4 | 77 | 99.97 | 90.00 | 50.00 | -25.00 | 180.00 | 0.123 | 0.200 | 0.500 | 1.250 |  |") !=
          std::string::npos);
  REQUIRE(md.find("cannot open 'b.mp4': No such file |") != std::string::npos);
}

TEST_CASE("trajectory writer: KITTI lines are the pose's 3x4 [R|t], no header", "[io][trajectory]") {
  std::ostringstream out;
  mvnav::io::TrajectoryWriter w(out, mvnav::io::TrajectoryFormat::kKitti);
  mvnav::OdometryRow r;
  r.pose = mvnav::Pose2{1.5, -0.25, std::numbers::pi / 2};
  w.write(r);
  r.pose = mvnav::Pose2{0.0, 0.0, 0.0};
  w.write(r);
  std::istringstream in(out.str());
  for (const auto& pose : {mvnav::Pose2{1.5, -0.25, std::numbers::pi / 2}, mvnav::Pose2{}}) {
    std::vector<double> m(12);
    for (double& v : m) REQUIRE(in >> v);
    const double c = std::cos(pose.yaw_rad), s = std::sin(pose.yaw_rad);
    const std::vector<double> expected{c, -s, 0, pose.x_m, s, c, 0, pose.y_m, 0, 0, 1, 0};
    for (std::size_t i = 0; i < 12; ++i) REQUIRE(m[i] == Approx(expected[i]).margin(1e-9));
  }
  double extra = 0.0;
  REQUIRE_FALSE(in >> extra);
  REQUIRE(out.str().find('#') == std::string::npos);
}
