// Mount self-calibration (mount_calibration.hpp) on exact synthetic fields: a true mount with
// errors (yaw, roll, pitch, height, lateral and forward offset, a distorting lens) is
// recovered from the nominal setup; curved drives, short drives and drives while turning are
// refused.
#include "catch.hpp"

#include "mvnav/camera.hpp"
#include "mvnav/error.hpp"
#include "mvnav/motion_field.hpp"
#include "mvnav/mount_calibration.hpp"
#include "mvnav/pose2.hpp"

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

using mvnav::CalibrationStatus;
using mvnav::CameraSetup;
using mvnav::deg_to_rad;
using mvnav::MotionField;
using mvnav::Pose2;

namespace {

constexpr std::uint16_t kScale = 32768;  // as FieldRectifier: 3e-5 px steps
constexpr double kTolRad = 1e-6;
constexpr double kTolM = 1e-6;

/// The nominal thesis rig the calibration starts from.
CameraSetup nominal() { return CameraSetup{}; }

/// The mount as it really is: 2 deg yaw, 1.5 deg roll, pitch 1 deg steeper, 2 cm higher,
/// 3 cm to the left and 2 cm further back than nominal.
CameraSetup misaligned() {
  CameraSetup s;
  s.height_m = 0.33;
  s.set_pitch_rad(nominal().pitch_rad() + deg_to_rad(1.0));
  s.yaw_rad = deg_to_rad(2.0);
  s.roll_rad = deg_to_rad(1.5);
  s.lateral_offset_m = 0.03;
  s.offset_m = 0.32;
  return s;
}

/// A lens with plumb_bob distortion, principal point off centre.
mvnav::CameraIntrinsics plumb_bob_lens() {
  mvnav::CameraIntrinsics k;
  k.fx_px = 505.0;
  k.fy_px = 498.0;
  k.cx_px = 163.2;
  k.cy_px = 117.9;
  k.model = mvnav::DistortionModel::kPlumbBob;
  k.coeffs = {-0.21, 0.08, 0.0012, -0.0008, 0.0};
  return k;
}

/// Exact field of the robot motion T_prev_cur (robot frame) seen by `cam`: each 16 px block
/// centre of the lower 60 % of the frame, measured at a point off the centre (its texture
/// centroid, as the offset from the int16 dst: FieldRectifier's convention), motion to where
/// that floor point was in the previous frame at 1/32768 px.
MotionField exact_field(const mvnav::CameraModel& cam, const Pose2& T_prev_cur, std::int64_t index) {
  const CameraSetup& s = cam.setup();
  MotionField f(s.width_px, s.height_px);
  f.reset(index, 0.1 * static_cast<double>(index), mvnav::PictureType::kP, s.width_px, s.height_px);
  std::mt19937 rng(static_cast<unsigned>(index) * 7919U + 1U);
  std::uniform_real_distribution<float> off(-4.0f, 4.0f);
  for (int r = 0; r < f.mb_rows(); ++r)
    for (int c = 0; c < f.mb_cols(); ++c) {
      const int dx = c * 16 + 8;
      const int dy = r * 16 + 8;
      const mvnav::BlockOffset o{off(rng), off(rng)};
      if (dy < 0.4 * s.height_px) continue;
      const Eigen::Vector2d m(dx + static_cast<double>(o.dx_px), dy + static_cast<double>(o.dy_px));
      const auto p = cam.floor_point_robot(m);
      if (!p) continue;
      const Eigen::Vector2d prev = T_prev_cur.transform(*p);
      const auto ref = cam.project_robot({prev.x(), prev.y(), 0.0});
      if (!ref) continue;
      mvnav::BlockVector v;
      v.source = -1;
      v.dst_x = static_cast<std::int16_t>(dx);
      v.dst_y = static_cast<std::int16_t>(dy);
      v.motion_scale = kScale;
      v.motion_x = static_cast<std::int32_t>(std::lround((ref->x() - m.x()) * kScale));
      v.motion_y = static_cast<std::int32_t>(std::lround((ref->y() - m.y()) * kScale));
      v.src_x = static_cast<std::int16_t>(v.dst_x + v.motion_x / kScale);
      v.src_y = static_cast<std::int16_t>(v.dst_y + v.motion_y / kScale);
      f.add(v);
      f.mutable_centroids().push_back(o);
    }
  return f;
}

/// A run: an I-frame, then one field per step.
std::vector<MotionField> run(const CameraSetup& truth, const std::vector<Pose2>& steps) {
  const mvnav::CameraModel cam(truth);
  std::vector<MotionField> fields;
  MotionField intra(truth.width_px, truth.height_px);
  intra.reset(0, 0.0, mvnav::PictureType::kI, truth.width_px, truth.height_px);
  fields.push_back(intra);
  for (std::size_t i = 0; i < steps.size(); ++i)
    fields.push_back(exact_field(cam, steps[i], static_cast<std::int64_t>(i) + 1));
  return fields;
}

/// T_prev_cur of a constant (v, w) step: arc length s, turn w.
Pose2 arc(double s_m, double w_rad) {
  if (w_rad == 0.0) return {s_m, 0.0, 0.0};
  const double r = s_m / w_rad;
  return {r * std::sin(w_rad), r * (1.0 - std::cos(w_rad)), w_rad};
}

std::vector<Pose2> straight(int frames, double step_m) {
  return std::vector<Pose2>(static_cast<std::size_t>(frames), arc(step_m, 0.0));
}

/// `frames` equal steps of a turn in place (or an arc, with step_m > 0).
std::vector<Pose2> turning(int frames, double w_deg, double step_m = 0.0) {
  return std::vector<Pose2>(static_cast<std::size_t>(frames), arc(step_m, deg_to_rad(w_deg)));
}

/// The nominal setup with `truth`'s lens.
CameraSetup start_for(const CameraSetup& truth) {
  CameraSetup s = nominal();
  s.intrinsics = truth.intrinsics;
  return s;
}

void check_mount(const mvnav::MountEstimate& est, const CameraSetup& truth, double tol_rad, double tol_m) {
  INFO(est.detail);
  REQUIRE(est.status == CalibrationStatus::kOk);
  CHECK(std::abs(est.setup.pitch_rad() - truth.pitch_rad()) < tol_rad);
  CHECK(std::abs(est.setup.roll_rad - truth.roll_rad) < tol_rad);
  CHECK(std::abs(est.setup.yaw_rad - truth.yaw_rad) < tol_rad);
  CHECK(std::abs(est.setup.height_m - truth.height_m) < tol_m);
}

}  // namespace

TEST_CASE("mount calibration recovers a misaligned mount from an exact straight drive", "[mount_calibration]") {
  const CameraSetup truth = misaligned();
  const auto fields = run(truth, straight(50, 0.02));
  for (const bool curvature : {true, false}) {
    INFO("fit_curvature " << curvature);
    const auto est = mvnav::calibrate_mount_straight(fields, nominal(), 1.0, {.fit_curvature = curvature});
    check_mount(est, truth, kTolRad, kTolM);
    CHECK(est.frames == 51);
    CHECK(est.frames_used == 50);
    CHECK(est.moving_frames == 50);
    CHECK(est.rms_px < 1e-4);
    CHECK(std::abs(est.heading_change_rad) < 1e-6);
    CHECK(est.lateral_deviation_m < 1e-6);
    CHECK(std::abs(est.curvature_per_m) < 1e-6);
    CHECK(est.sigma.yaw_rad > 0.0);
    CHECK(est.sigma.height_m > 0.0);
    // Untouched: the lens and the offsets.
    CHECK(est.setup.offset_m == nominal().offset_m);
    CHECK(est.setup.hfov_rad == nominal().hfov_rad);
  }
}

TEST_CASE("mount calibration recovers the mount and centre through a plumb_bob lens", "[mount_calibration]") {
  CameraSetup truth = misaligned();
  truth.intrinsics = plumb_bob_lens();
  const auto est = mvnav::calibrate_mount_straight(run(truth, straight(50, 0.02)), start_for(truth), 1.0);
  check_mount(est, truth, kTolRad, kTolM);
  const auto turn_run = run(truth, std::vector<Pose2>(60, arc(0.0, deg_to_rad(3.0))));
  const auto centre = mvnav::calibrate_rotation_centre(turn_run, est.setup);
  INFO(centre.detail);
  REQUIRE(centre.status == CalibrationStatus::kOk);
  CHECK(std::abs(centre.setup.offset_m - truth.offset_m) < kTolM);
  CHECK(std::abs(centre.setup.lateral_offset_m - truth.lateral_offset_m) < kTolM);
  // Both drives in one fit, through the lens as well.
  const auto cal = mvnav::calibrate_mount(run(truth, straight(50, 0.02)), turn_run, start_for(truth), 1.0);
  REQUIRE(cal.ok());
  check_mount(cal.mount, truth, kTolRad, kTolM);
  CHECK(std::abs(cal.setup.offset_m - truth.offset_m) < kTolM);
  CHECK(std::abs(cal.setup.lateral_offset_m - truth.lateral_offset_m) < kTolM);
  CHECK(cal.setup.intrinsics == truth.intrinsics);
}

TEST_CASE("mount calibration finds the rotation centre from an exact turn in place", "[mount_calibration]") {
  const CameraSetup truth = misaligned();
  CameraSetup mount = truth;  // the straight drive's result; offsets still nominal
  mount.offset_m = nominal().offset_m;
  mount.lateral_offset_m = nominal().lateral_offset_m;
  for (const double w_deg : {3.0, -2.0}) {
    INFO("turn rate " << w_deg << " deg per frame");
    const auto fields = run(truth, std::vector<Pose2>(60, arc(0.0, deg_to_rad(w_deg))));
    const auto est = mvnav::calibrate_rotation_centre(fields, mount);
    INFO(est.detail);
    REQUIRE(est.status == CalibrationStatus::kOk);
    CHECK(std::abs(est.setup.offset_m - truth.offset_m) < kTolM);
    CHECK(std::abs(est.setup.lateral_offset_m - truth.lateral_offset_m) < kTolM);
    CHECK(std::abs(est.turn_rad - deg_to_rad(60 * w_deg)) < 1e-6);
    CHECK(est.centre_drift_m < 1e-6);
    CHECK(est.offset_sigma_m > 0.0);
    // The mount itself is kept.
    CHECK(est.setup.yaw_rad == mount.yaw_rad);
    CHECK(est.setup.height_m == mount.height_m);
  }
}

TEST_CASE("mount calibration of a slightly curved drive with a turn: the curvature's lever arm from the turn",
          "[mount_calibration]") {
  const CameraSetup truth = misaligned();
  // 1 deg of heading change over 1 m: without the curvature fit the yaw is 0.9 deg off.
  const auto straight_run = run(truth, std::vector<Pose2>(50, arc(0.02, deg_to_rad(1.0 / 50))));
  const auto turn_run = run(truth, std::vector<Pose2>(60, arc(0.0, deg_to_rad(-3.0))));
  for (const bool joint : {true, false}) {
    INFO("joint fit " << joint);
    const auto cal = mvnav::calibrate_mount(straight_run, turn_run, nominal(), 1.0, {.joint_fit = joint}, 3);
    REQUIRE(cal.ok());
    REQUIRE(cal.centre);
    check_mount(cal.mount, truth, kTolRad, kTolM);
    CHECK(std::abs(cal.mount.heading_change_rad - deg_to_rad(1.0)) < 1e-6);
    CHECK(std::abs(cal.mount.curvature_per_m - deg_to_rad(1.0)) < 1e-6);
    CHECK(std::abs(cal.setup.offset_m - truth.offset_m) < kTolM);
    CHECK(std::abs(cal.setup.lateral_offset_m - truth.lateral_offset_m) < kTolM);
    CHECK(std::abs(cal.centre->turn_rad - deg_to_rad(-180.0)) < 1e-6);
    CHECK(cal.setup.yaw_rad == cal.mount.setup.yaw_rad);
    CHECK(cal.setup.height_m == cal.mount.setup.height_m);
    CHECK(cal.centre->offset_sigma_m > 0.0);
    CHECK(cal.centre->lateral_offset_sigma_m > 0.0);
    CHECK(cal.mount.sigma.roll_rad > 0.0);
    CHECK(cal.mount.sigma.height_m > 0.0);
  }
  // Without a turn: the mount alone, offsets as given.
  const auto alone = mvnav::calibrate_mount(straight_run, {}, nominal(), 1.0);
  CHECK(alone.ok());
  CHECK_FALSE(alone.centre);
  CHECK(alone.setup.offset_m == nominal().offset_m);
}

TEST_CASE("mount calibration resists bad vectors", "[mount_calibration]") {
  const CameraSetup truth = misaligned();
  auto fields = run(truth, straight(50, 0.02));
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::uniform_int_distribution<int> wild(-12 * kScale, 12 * kScale);
  for (auto& f : fields)
    for (auto& v : f.mutable_vectors())
      if (u(rng) < 0.2) {  // 20 % wrong matches, up to 12 px off
        v.motion_x += wild(rng);
        v.motion_y += wild(rng);
      }
  const auto est = mvnav::calibrate_mount_straight(fields, nominal(), 1.0);
  check_mount(est, truth, 1e-5, 1e-5);
  CHECK(est.inliers < est.vectors * 0.85);
}

TEST_CASE("mount calibration uses only measured frames and interpolates the missing steps", "[mount_calibration]") {
  const CameraSetup truth = misaligned();
  auto fields = run(truth, straight(50, 0.02));
  // An intra frame and a field of future vectors only, mid-drive: their steps are interpolated.
  fields[20].reset(20, 2.0, mvnav::PictureType::kI, truth.width_px, truth.height_px);
  for (auto& v : fields[30].mutable_vectors()) v.source = 1;
  const auto est = mvnav::calibrate_mount_straight(fields, nominal(), 1.0);
  check_mount(est, truth, kTolRad, kTolM);
  CHECK(est.frames_used == 48);
  CHECK(est.frames_interpolated == 2);
}

TEST_CASE("mount calibration refuses drives that cannot determine the mount", "[mount_calibration]") {
  const CameraSetup truth = misaligned();
  SECTION("a curved drive") {
    std::vector<Pose2> steps(50, arc(0.02, deg_to_rad(10.0 / 50)));  // 10 deg over 1 m
    const auto est = mvnav::calibrate_mount_straight(run(truth, steps), nominal(), 1.0);
    CHECK(est.status == CalibrationStatus::kNotStraight);
    CHECK_THAT(est.detail, Catch::Contains("heading changed by 10.0"));
    CHECK(est.setup.height_m != nominal().height_m);  // what was found is kept for diagnostics
  }
  SECTION("a drive that swerves and comes back to its heading") {
    std::vector<Pose2> steps;
    for (int i = 0; i < 50; ++i) steps.push_back(arc(0.02, deg_to_rad((i / 12) % 2 == 0 ? 0.4 : -0.4)));
    const auto est = mvnav::calibrate_mount_straight(run(truth, steps), nominal(), 1.0);
    CHECK(est.status == CalibrationStatus::kNotStraight);
    CHECK_THAT(est.detail, Catch::Contains("left the straight line"));
  }
  SECTION("too few frames") {
    const auto est = mvnav::calibrate_mount_straight(run(truth, straight(5, 0.06)), nominal(), 0.3);
    CHECK(est.status == CalibrationStatus::kTooFewFrames);
    CHECK(est.setup == nominal());
  }
  SECTION("a distance too short") {
    const auto est = mvnav::calibrate_mount_straight(run(truth, straight(20, 0.005)), nominal(), 0.1);
    CHECK(est.status == CalibrationStatus::kTooShort);
    CHECK_THAT(est.detail, Catch::Contains("10.0 cm is too short"));
  }
  SECTION("a robot standing still") {
    const auto est = mvnav::calibrate_mount_straight(run(truth, straight(30, 0.0)), nominal(), 1.0);
    CHECK(est.status == CalibrationStatus::kTooShort);
    CHECK_THAT(est.detail, Catch::Contains("in only 0 frames"));
  }
  SECTION("a camera looking straight down: roll and yaw are one rotation") {
    CameraSetup down = truth;
    down.axis_distance_m = 0.0;
    CameraSetup start = nominal();
    start.axis_distance_m = 0.0;
    const auto est = mvnav::calibrate_mount_straight(run(down, straight(50, 0.02)), start, 1.0);
    CHECK(est.status == CalibrationStatus::kDegenerate);
  }
  SECTION("invalid input") {
    const auto fields = run(truth, straight(20, 0.02));
    CHECK_THROWS_AS(mvnav::calibrate_mount_straight(fields, nominal(), 0.0), mvnav::ConfigError);
    CHECK_THROWS_AS(mvnav::calibrate_mount_straight(fields, nominal(), 1.0, {.min_vectors = 2}), mvnav::ConfigError);
    CameraSetup other = nominal();
    other.width_px = 640;
    CHECK_THROWS_AS(mvnav::calibrate_mount_straight(fields, other, 1.0), mvnav::ConfigError);
  }
}

TEST_CASE("mount calibration refuses turns that cannot determine the rotation centre", "[mount_calibration]") {
  const CameraSetup truth = misaligned();
  CameraSetup mount = truth;
  mount.offset_m = nominal().offset_m;
  mount.lateral_offset_m = 0.0;
  SECTION("a turn too small") {
    const auto est = mvnav::calibrate_rotation_centre(run(truth, turning(10, 1.0)), mount);
    CHECK(est.status == CalibrationStatus::kTurnTooSmall);
    CHECK_THAT(est.detail, Catch::Contains("the turn measured 10.0 deg"));
  }
  SECTION("turning while driving, then in place") {
    std::vector<Pose2> steps(30, arc(0.01, deg_to_rad(3.0)));
    steps.insert(steps.end(), 30, arc(0.0, deg_to_rad(3.0)));
    const auto est = mvnav::calibrate_rotation_centre(run(truth, steps), mount);
    CHECK(est.status == CalibrationStatus::kNotInPlace);
    CHECK_THAT(est.detail, Catch::Contains("rotation centre moved"));
  }
  SECTION("an arc all the way: a turn about a point off to the side") {
    const auto est = mvnav::calibrate_rotation_centre(run(truth, turning(60, 3.0, 0.02)), mount);
    CHECK(est.status == CalibrationStatus::kNotInPlace);
    CHECK_THAT(est.detail, Catch::Contains("from the configured one"));
  }
}
