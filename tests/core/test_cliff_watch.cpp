// CliffWatch, the per-frame path of a precipice watch: its steps and decisions are those of
// the estimator and detector it wraps (planar, thesis, a rectified real camera), counted, with
// the run's odometry; the stall check on the frames' clock; misuse is refused.
#include "catch.hpp"
#include "synthetic_field.hpp"

#include "mvnav/camera.hpp"
#include "mvnav/cliff_watch.hpp"
#include "mvnav/error.hpp"
#include "mvnav/planar.hpp"
#include "mvnav/precipice.hpp"
#include "mvnav/rectify.hpp"
#include "mvnav/vodometry.hpp"

#include <cmath>
#include <numbers>
#include <vector>

using mvnav::CliffWatch;
using mvnav::CliffWatchParams;
using mvnav::OdometryMethod;
using mvnav::PrecipiceParams;

namespace {

/// Ten frames of 2 cm forward per frame, then three P-frames without vectors (a blinded
/// camera while the robot is commanded forward: the fail-safe PANIC).
std::vector<mvnav::MotionField> run_of(const mvnav::CameraModel& cam) {
  std::vector<mvnav::MotionField> fields;
  for (int i = 0; i < 13; ++i) {
    mvnav::MotionField f = i < 10 ? mvnav::testing::exact_field(cam, 0.02, 0.0, 0.0)
                                  : mvnav::MotionField(cam.setup().width_px, cam.setup().height_px);
    if (i >= 10) f.reset(i, i / 10.0, mvnav::PictureType::kP, cam.setup().width_px, cam.setup().height_px);
    f.set_frame_index(i);
    f.set_time_s(i / 10.0);
    fields.push_back(std::move(f));
  }
  return fields;
}

mvnav::PrecipiceContext forward_context() {
  mvnav::PrecipiceContext ctx;
  ctx.commanded_forward = true;
  ctx.frame_period_s = 0.1;
  return ctx;
}

void check_same(const mvnav::PrecipiceReport& a, const mvnav::PrecipiceReport& b) {
  CHECK(a.frame_index == b.frame_index);
  CHECK(a.state == b.state);
  CHECK(a.reason == b.reason);
  CHECK(a.panic == b.panic);
  CHECK(a.watching == b.watching);
  CHECK(a.warning == b.warning);
}

}  // namespace

TEST_CASE("CliffWatch: planar steps and decisions are the estimator's and the detector's, counted",
          "[core][cliff-watch]") {
  const mvnav::CameraSetup setup{};
  const mvnav::CameraModel cam(setup);
  CliffWatchParams p;
  p.precipice = PrecipiceParams::planar();
  CliffWatch watch(setup, p);
  const mvnav::LookupTable lut(setup.ideal());
  mvnav::PlanarEstimator planar;
  mvnav::PrecipiceDetector detector(lut, p.precipice);
  mvnav::VOdometry visual(lut.setup(), p.thesis);
  const auto ctx = forward_context();
  std::int64_t panics = 0, first_panic = -1;
  for (const mvnav::MotionField& f : run_of(cam)) {
    INFO("frame " << f.frame_index());
    const mvnav::OdometryStep want = mvnav::to_odometry_step(planar.estimate(f, lut));
    const mvnav::OdometryStep& got = watch.estimate(f);
    CHECK(got.status == want.status);
    CHECK(got.motion == want.motion);
    CHECK(got.forward_m == want.forward_m);
    CHECK(got.yaw_rad == want.yaw_rad);
    const mvnav::PrecipiceReport& r = watch.decide(ctx);
    check_same(r, detector.update(f, want, ctx));
    visual.apply(want);
    if (r.panic && first_panic < 0) first_panic = r.frame_index;
    panics += r.panic ? 1 : 0;
  }
  CHECK(panics > 0);  // the blinded frames while commanded forward
  CHECK(watch.counts().frames == 13);
  CHECK(watch.counts().panics == panics);
  CHECK(watch.counts().first_panic_frame == first_panic);
  CHECK(watch.odometry().distance_m() == visual.distance_m());
  CHECK(watch.odometry().distance_m() == Approx(0.20).margin(0.01));
  CHECK(watch.classification() == nullptr);
  CHECK(watch.near_view_m() == lut.geometry().bottom_distance_m);
  CHECK(watch.eval_top_fraction() == mvnav::PlanarParams{}.eval_top_fraction);
}

TEST_CASE("CliffWatch: the stall check is the detector's, and a stall PANIC counts", "[core][cliff-watch]") {
  const mvnav::CameraSetup setup{};
  const mvnav::CameraModel cam(setup);
  CliffWatchParams p;
  p.precipice = PrecipiceParams::planar();
  CliffWatch watch(setup, p);
  const auto ctx = forward_context();
  CHECK(std::isinf(watch.overdue_at_s(ctx)));  // before the first frame
  const auto fields = run_of(cam);
  for (int i = 0; i < 5; ++i) {
    (void)watch.estimate(fields[static_cast<std::size_t>(i)]);
    REQUIRE_FALSE(watch.decide(ctx).panic);
  }
  const double due_s = watch.overdue_at_s(ctx);
  REQUIRE(std::isfinite(due_s));
  CHECK(due_s > 0.4);
  CHECK_FALSE(watch.overdue(due_s - 0.01, ctx).has_value());
  CHECK(watch.counts().panics == 0);
  const auto stall = watch.overdue(due_s + 0.05, ctx);
  REQUIRE(stall.has_value());
  CHECK(stall->panic);
  CHECK(stall->reason == mvnav::DangerReason::kFrameGap);
  CHECK(stall->frame_index == 4);
  CHECK(watch.counts().panics == 1);
  CHECK(watch.counts().first_panic_frame == 4);
  CHECK(watch.counts().frames == 5);
}

TEST_CASE("CliffWatch: the thesis method is VOdometryEstimator's, with its records kept for pictures",
          "[core][cliff-watch]") {
  const mvnav::CameraSetup setup{};
  const mvnav::CameraModel cam(setup);
  CliffWatchParams p;
  p.method = OdometryMethod::kThesis;
  p.thesis_debug = true;
  CliffWatch watch(setup, p);
  mvnav::VOdometryEstimator thesis(setup, p.thesis);
  mvnav::PrecipiceDetector detector(thesis.lut(), p.precipice);
  for (const mvnav::MotionField& f : run_of(cam)) {
    INFO("frame " << f.frame_index());
    mvnav::StepDebug debug;
    const mvnav::OdometryStep want = thesis.estimate(f, &debug);
    const mvnav::OdometryStep& got = watch.estimate(f);
    CHECK(got.motion == want.motion);
    CHECK(got.forward_m == want.forward_m);
    REQUIRE(watch.classification() != nullptr);
    CHECK(watch.classification()->vectors.size() == debug.classification.vectors.size());
    CHECK(watch.classification()->motion == debug.classification.motion);
    check_same(watch.decide({}), detector.update(f, want, {}));
  }
  CHECK(watch.eval_top_fraction() == p.thesis.eval_top_fraction);
}

TEST_CASE("CliffWatch: a real camera's fields are rectified and fitted at their exact positions",
          "[core][cliff-watch]") {
  mvnav::CameraSetup setup{};
  setup.roll_rad = 2.0 * std::numbers::pi / 180.0;
  const mvnav::CameraModel cam(setup);
  CliffWatch watch(setup, {});
  mvnav::FieldRectifier rectifier(setup);
  REQUIRE_FALSE(rectifier.is_identity());
  mvnav::PlanarParams pp;
  pp.exact_positions = true;
  mvnav::PlanarEstimator planar(pp);
  const mvnav::LookupTable lut(rectifier.ideal_setup());
  for (const mvnav::MotionField& f : run_of(cam)) {
    const mvnav::OdometryStep want = mvnav::to_odometry_step(planar.estimate(rectifier.apply(f), lut));
    const mvnav::OdometryStep& got = watch.estimate(f);
    CHECK(got.forward_m == want.forward_m);
    CHECK(got.yaw_rad == want.yaw_rad);
    (void)watch.decide({});
  }
  CHECK(watch.odometry().distance_m() == Approx(0.20).margin(0.01));
}

TEST_CASE("CliffWatch: a decision needs a frame, the method must be known", "[core][cliff-watch]") {
  CliffWatch watch(mvnav::CameraSetup{}, {});
  CHECK_THROWS_AS(watch.decide({}), mvnav::ConfigError);
  CliffWatchParams bad;
  bad.method = static_cast<OdometryMethod>(7);
  CHECK_THROWS_AS(CliffWatch(mvnav::CameraSetup{}, bad), mvnav::ConfigError);
  CliffWatchParams bad_precipice;
  bad_precipice.precipice.patch_ratio = 1.5;
  CHECK_THROWS_AS(CliffWatch(mvnav::CameraSetup{}, bad_precipice), mvnav::ConfigError);
}
