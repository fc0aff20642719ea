// An odometry run's rows, its search-range check and its bias calibration: the library side of
// mvnav-odom's per-frame loop.
#include "catch.hpp"
#include "synthetic_field.hpp"

#include "mvnav/error.hpp"
#include "mvnav/odometry_run.hpp"
#include "mvnav/search_limit.hpp"

#include <cmath>
#include <limits>

namespace {

/// n frames of straight driving, dx m a frame: frame 0 an I-frame, then exact P fields.
mvnav::MotionField straight_field(const mvnav::CameraModel& cam, int i, double dx) {
  mvnav::MotionField f =
      mvnav::testing::exact_field(cam, dx, 0.0, 0.0, 65535, i == 0 ? mvnav::PictureType::kI : mvnav::PictureType::kP);
  if (i == 0) f.mutable_vectors().clear();
  f.set_frame_index(i);
  f.set_time_s(i * 0.1);
  return f;
}

mvnav::OdometryRun make_run(mvnav::OdometryMethod method) {
  mvnav::OdometryRunParams p;
  p.pipeline.method = method;
  p.pipeline.planar.nonholonomic_sigma_m = 0.0;
  p.planar_uses = true;
  return mvnav::OdometryRun([](int, int) { return mvnav::CameraSetup{}; }, p, "clip.mp4");
}

}  // namespace

TEST_CASE("odometry run: a row takes the planar fit or the thesis step", "[core][odometry_run]") {
  mvnav::PipelineFrame f;
  f.frame_index = 7;
  f.time_s = 0.7;
  f.type = mvnav::PictureType::kP;
  f.planar.dominant = mvnav::MotionClass::kForward;
  f.planar.inliers = 42;
  f.planar.forward_m = 0.01;
  f.planar.yaw_rad = 0.002;
  f.step.motion = mvnav::MotionClass::kLeft;
  f.step.valid_blocks = 9;
  f.step.forward_m = 0.0;
  f.step.yaw_rad = 0.03;
  f.distance_m = 0.5;
  f.turn_rad = 0.1;
  f.pose = mvnav::Pose2{0.4, 0.05, 0.1};
  const mvnav::OdometryRow planar = mvnav::odometry_row(f, mvnav::OdometryMethod::kPlanar);
  CHECK(planar.frame == 7);
  CHECK(planar.time_s == 0.7);
  CHECK(planar.type == mvnav::PictureType::kP);
  CHECK(planar.motion == mvnav::MotionClass::kForward);
  CHECK(planar.valid_blocks == 42);
  CHECK(planar.step_m == 0.01);
  CHECK(planar.step_rad == 0.002);
  CHECK(planar.distance_m == 0.5);
  CHECK(planar.angle_rad == 0.1);
  CHECK(planar.pose.x_m == 0.4);
  const mvnav::OdometryRow thesis = mvnav::odometry_row(f, mvnav::OdometryMethod::kThesis);
  CHECK(thesis.motion == mvnav::MotionClass::kLeft);
  CHECK(thesis.valid_blocks == 9);
  CHECK(thesis.step_rad == 0.03);
  CHECK(thesis.distance_m == 0.5);
}

TEST_CASE("odometry run: exact fields give the pipeline's rows and totals", "[core][odometry_run]") {
  for (const auto method : {mvnav::OdometryMethod::kPlanar, mvnav::OdometryMethod::kThesis}) {
    mvnav::OdometryRun run = make_run(method);
    CHECK_FALSE(run.started());
    const mvnav::CameraModel cam(mvnav::CameraSetup{});
    for (int i = 0; i < 11; ++i) {
      const mvnav::MotionField raw = straight_field(cam, i, 0.02);
      const mvnav::OdometryRunFrame& f = run.push(raw, nullptr);
      CHECK(f.row.frame == i);
      CHECK(f.raw == &raw);
      CHECK(f.row.distance_m == f.frame->distance_m);
      // The planar method's per-vector uses: one per vector of the analysed field.
      if (method == mvnav::OdometryMethod::kPlanar && i > 0) {
        REQUIRE(f.planar_uses != nullptr);
        CHECK(f.planar_uses->size() == f.field->size());
      }
    }
    CHECK(run.started());
    CHECK(run.frames() == 11);
    CHECK(run.distance_m() == Approx(0.2).epsilon(0.02));
    CHECK(run.pose().x_m == Approx(0.2).epsilon(0.02));
    REQUIRE(run.pipeline() != nullptr);
    CHECK(run.search_limit().steps() == 0);  // no search range known: nothing counted
  }
}

TEST_CASE("odometry run: a frame of another size is refused naming the input", "[core][odometry_run]") {
  mvnav::OdometryRun run = make_run(mvnav::OdometryMethod::kPlanar);
  (void)run.camera_for(mvnav::MotionField(320, 240));
  CHECK_NOTHROW(run.camera_for(mvnav::MotionField(320, 240)));
  CHECK_THROWS_WITH(run.camera_for(mvnav::MotionField(160, 120)),
                    Catch::Contains("'clip.mp4': frame 0 is 160x120, earlier frames were 320x240"));
}

TEST_CASE("odometry run: the bias that makes a run exact, or none", "[core][odometry_run]") {
  REQUIRE(mvnav::corrected_bias(98.0, 100.0, 1.0).has_value());
  CHECK(*mvnav::corrected_bias(98.0, 100.0, 1.0) == Approx(mvnav::calibrate_bias(98.0, 100.0)));
  CHECK(*mvnav::corrected_bias(98.0, 100.0, 1.1) == Approx(1.1 * mvnav::calibrate_bias(98.0, 100.0)));
  CHECK_FALSE(mvnav::corrected_bias(0.0, 100.0, 1.0).has_value());
  CHECK_FALSE(mvnav::corrected_bias(-98.0, 100.0, 1.0).has_value());
}

TEST_CASE("search limit: steps near the range are counted and warned about", "[core][search_limit]") {
  CHECK(mvnav::known_search_range_px("h263") == 16.0);
  CHECK(mvnav::known_search_range_px("mpeg4") == 0.0);
  mvnav::SearchLimitMonitor unknown(0.0);
  unknown.add(100.0, true);
  CHECK(unknown.steps() == 0);
  CHECK(unknown.warning("x").empty());

  mvnav::SearchLimitMonitor m(16.0);
  m.add(2.0, false);                                        // far from it
  m.add(std::numeric_limits<double>::quiet_NaN(), false);   // unknown motion
  m.add(13.0, false);                                       // above 0.75 of the range
  m.add(1.0, true);                                         // flagged by the estimator
  CHECK(m.steps() == 4);
  CHECK(m.near_limit() == 2);
  CHECK(m.share() == Approx(0.5));
  CHECK_THAT(m.warning("clip.mp4"), Catch::Contains("'clip.mp4': 2 of 4 steps (50 %)") &&
                                        Catch::Contains("search range (16 px)"));
  CHECK(m.warning("clip.mp4", 0.5).empty());
}

TEST_CASE("odometry run: pipeline params follow the thesis params' evaluated area only when it was set",
          "[core][odometry_run]") {
  mvnav::VOdometryParams thesis;
  const auto defaults = mvnav::odometry_pipeline_params(mvnav::OdometryMethod::kPlanar, thesis);
  CHECK(defaults.method == mvnav::OdometryMethod::kPlanar);
  CHECK(defaults.planar.eval_top_fraction == mvnav::PlanarParams{}.eval_top_fraction);
  thesis.eval_top_fraction = 0.3;
  thesis.drop_leaving_blocks = !thesis.drop_leaving_blocks;
  const auto set = mvnav::odometry_pipeline_params(mvnav::OdometryMethod::kThesis, thesis);
  CHECK(set.method == mvnav::OdometryMethod::kThesis);
  CHECK(set.planar.eval_top_fraction == 0.3);
  CHECK(set.thesis.eval_top_fraction == 0.3);
  CHECK(set.planar.drop_leaving_blocks == thesis.drop_leaving_blocks);
}

TEST_CASE("odometry run: the bias calibration report", "[core][odometry_run]") {
  std::vector<std::string> lines;
  const auto print = [&lines](const std::string& l) { lines.push_back(l); };
  mvnav::OdometryRun planar = make_run(mvnav::OdometryMethod::kPlanar);
  mvnav::report_bias_calibration(planar, std::nullopt, std::nullopt, print);
  CHECK(lines.empty());
  CHECK_THROWS_WITH(mvnav::report_bias_calibration(planar, 100.0, std::nullopt, print),
                    Catch::Matchers::Contains("applies to --method thesis"));
  // A run that measured nothing cannot tell a bias.
  mvnav::OdometryRun thesis = make_run(mvnav::OdometryMethod::kThesis);
  CHECK_THROWS_WITH(mvnav::report_bias_calibration(thesis, 100.0, std::nullopt, print),
                    Catch::Matchers::Contains("--calibrate-distance-cm 100: the run measured 0.000 cm"));
  CHECK(lines.empty());
}
