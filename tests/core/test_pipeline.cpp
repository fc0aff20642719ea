// The library's odometry pipeline on exact fields: it integrates the steps to the true pose,
// for any lens and mount, and says which path each step took.
#include "catch.hpp"
#include "synthetic_field.hpp"

#include "mvnav/error.hpp"
#include "mvnav/pipeline.hpp"

#include <cmath>

using mvnav::deg_to_rad;

namespace {

/// n frames of a constant (v, w) arc: frame 0 an I-frame, then exact P fields.
mvnav::Pose2 drive(mvnav::OdometryPipeline& p, const mvnav::CameraSetup& s, int n, double v_m, double w_rad) {
  const mvnav::CameraModel cam(s);
  const double dy = w_rad != 0.0 ? v_m / w_rad * (1.0 - std::cos(w_rad)) : 0.0;
  const double dx = w_rad != 0.0 ? v_m / w_rad * std::sin(w_rad) : v_m;
  mvnav::Pose2 truth{};
  for (int i = 0; i < n; ++i) {
    mvnav::MotionField f = mvnav::testing::exact_field(cam, dx, dy, w_rad, 65535,
                                                       i == 0 ? mvnav::PictureType::kI : mvnav::PictureType::kP);
    if (i == 0) f.mutable_vectors().clear();
    f.set_frame_index(i);
    f.set_time_s(i * 0.1);
    const mvnav::PipelineFrame& r = p.push(f, nullptr);
    CHECK(r.frame_index == i);
    CHECK(r.path == mvnav::StepPath::kDecoded);  // no pictures
    if (i > 0) truth = mvnav::compose(truth, mvnav::Pose2{dx, dy, w_rad});
  }
  return truth;
}

}  // namespace

TEST_CASE("pipeline: exact fields integrate to the true pose, ideal and real cameras", "[core][pipeline]") {
  mvnav::CameraSetup mount;
  mount.yaw_rad = deg_to_rad(2.0);
  mount.roll_rad = deg_to_rad(-1.5);
  mount.lateral_offset_m = 0.03;
  for (const mvnav::CameraSetup& s : {mvnav::CameraSetup{}, mount}) {
    mvnav::OdometryPipelineParams pp;
    pp.planar.nonholonomic_sigma_m = 0.0;
    mvnav::OdometryPipeline p(s, pp);
    const mvnav::Pose2 truth = drive(p, s, 40, 0.015, deg_to_rad(0.8));
    CHECK(p.frames() == 40);
    CHECK(p.last().pose.x_m == Approx(truth.x_m).margin(1e-5));
    CHECK(p.last().pose.y_m == Approx(truth.y_m).margin(1e-5));
    CHECK(p.last().pose.yaw_rad == Approx(truth.yaw_rad).margin(1e-6));
    CHECK(p.last().step.status == mvnav::StepStatus::kOk);
  }
}

TEST_CASE("pipeline: the thesis method runs through it too", "[core][pipeline]") {
  mvnav::OdometryPipelineParams pp;
  pp.method = mvnav::OdometryMethod::kThesis;
  mvnav::OdometryPipeline p(mvnav::CameraSetup{}, pp);
  (void)drive(p, mvnav::CameraSetup{}, 11, 0.02, 0.0);
  CHECK(p.last().distance_m == Approx(0.2).epsilon(0.02));
  CHECK(p.last().step.motion == mvnav::MotionClass::kForward);
}

TEST_CASE("pipeline: a changing frame size and a camera the method cannot use are refused", "[core][pipeline]") {
  mvnav::OdometryPipeline p(mvnav::CameraSetup{});
  mvnav::MotionField f(160, 120);
  f.reset(0, 0.0, mvnav::PictureType::kI, 160, 120);
  CHECK_THROWS_AS(p.push(f, nullptr), mvnav::FormatError);
  mvnav::CameraSetup nadir;
  nadir.set_pitch_rad(deg_to_rad(90.0));
  CHECK_NOTHROW(mvnav::OdometryPipeline(nadir));
  mvnav::OdometryPipelineParams thesis;
  thesis.method = mvnav::OdometryMethod::kThesis;
  CHECK_THROWS_WITH(mvnav::OdometryPipeline(nadir, thesis), Catch::Contains("behind the camera"));
  mvnav::OdometryPipelineParams bad;
  bad.max_baseline_frames = 99;
  CHECK_THROWS_WITH(mvnav::OdometryPipeline(mvnav::CameraSetup{}, bad), Catch::Contains("max_baseline_frames"));
}
