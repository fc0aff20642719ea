#include "catch.hpp"

#include "mvnav/error.hpp"
#include "mvnav/long_baseline.hpp"
#include "mvnav/planar.hpp"
#include "mvnav/pose2.hpp"

#include <cmath>
#include <algorithm>
#include <numbers>
#include <vector>

namespace {

mvnav::PlanarStep fit(const mvnav::Pose2& t, double motion_px, int inliers = 100) {
  mvnav::PlanarStep s;
  s.status = mvnav::PlanarStatus::kOk;
  s.forward_m = t.x_m, s.lateral_m = t.y_m, s.yaw_rad = t.yaw_rad;
  s.model_motion_px = motion_px;
  s.inliers = inliers;
  return s;
}

}  // namespace

TEST_CASE("long baseline: the baseline is the shortest whose steps move the image enough", "[core][long_baseline]") {
  mvnav::LongBaselineParams p;  // target 8 px, slow below 8 px, at most 12 frames
  mvnav::LongBaseline lb(p);
  const mvnav::Pose2 step{0.001, 0.0, 0.0};
  mvnav::Pose2 pose{};
  CHECK(lb.baseline(fit(step, 1.0)) == 0);  // no history yet
  for (int k = 0; k < 20; ++k) lb.record(pose = mvnav::compose(pose, step), 1.0);
  CHECK(lb.history() == 12);
  CHECK(lb.baseline(fit(step, 1.0)) == 8);    // 8 steps of 1 px
  CHECK(lb.baseline(fit(step, 0.25)) == 9);   // 0.25 + 7 px < 8 px at 8 frames, 8.25 at 9
  mvnav::LongBaseline crawl(p);
  for (int k = 0; k < 20; ++k) crawl.record(pose, 0.25);
  CHECK(crawl.baseline(fit(step, 0.25)) == 12);  // 3 px in 12 frames: the longest kept
  CHECK(lb.baseline(fit(step, 9.0)) == 0);    // not slow
  mvnav::PlanarStep intra = fit(step, 1.0);
  intra.status = mvnav::PlanarStatus::kIntraFrame;
  CHECK(lb.baseline(intra) == 0);
  // A step of unknown size (an intra frame carried on) ends the baseline before it.
  mvnav::LongBaseline gap(p);
  gap.record(pose, 1.0);
  gap.record(pose, std::nan(""));
  gap.record(pose, 1.0);
  CHECK(gap.baseline(fit(step, 1.0)) == 2);
}

TEST_CASE("long baseline: steps from long measurements telescope to the measured poses", "[core][long_baseline]") {
  // A constant arc; every frame measured exactly against the frame d back: each step comes
  // out as the true step, and the poses as the truth.
  mvnav::LongBaseline lb;
  const mvnav::Pose2 step{0.002, 0.002 * std::tan(0.001), 0.002};
  std::vector<mvnav::Pose2> truth{mvnav::Pose2{}};
  lb.record(truth.back(), 1.0);
  for (int i = 1; i < 40; ++i) {
    truth.push_back(mvnav::compose(truth.back(), step));
    const mvnav::PlanarStep one = fit(mvnav::Pose2{step.x_m * 0.9, step.y_m, step.yaw_rad}, 1.0);  // biased
    const int d = lb.baseline(one);
    mvnav::PlanarStep out = one;
    if (d >= 2) {
      const mvnav::Pose2 pred = lb.predicted(d, one);
      const mvnav::Pose2 t = mvnav::compose(truth[static_cast<std::size_t>(i - d)].inverse(), truth.back());
      CHECK(std::abs(pred.x_m - t.x_m) < 0.0003);  // the seed: off by the biased last step only
      REQUIRE(lb.step(d, fit(t, 8.0), one, out));
      CHECK(out.forward_m == Approx(step.x_m).margin(1e-12));
      CHECK(out.lateral_m == Approx(step.y_m).margin(1e-12));
      CHECK(out.yaw_rad == Approx(step.yaw_rad).margin(1e-12));
    }
    const mvnav::Pose2 prev = i == 1 ? mvnav::Pose2{} : truth[static_cast<std::size_t>(i - 1)];
    lb.record(d >= 2 ? mvnav::compose(prev, mvnav::Pose2{out.forward_m, out.lateral_m, out.yaw_rad}) : truth.back(),
              1.0);
  }
}

TEST_CASE("long baseline: a crawl the kept frames do not reach is measured against the held key",
          "[core][long_baseline]") {
  // 0.25 px and 0.1 mm a frame: 12 kept frames move the image 3 px, the target is 8 px.
  mvnav::LongBaseline lb;
  const mvnav::Pose2 step{0.0001, 0.0, 0.0};
  std::vector<mvnav::Pose2> truth{mvnav::Pose2{}};
  lb.record(truth.back(), 0.25);
  REQUIRE(lb.key_due(0.25));  // no key yet
  lb.hold_key();
  CHECK(lb.key_frames_back() == 1);
  CHECK_FALSE(lb.key_due(0.25));
  CHECK_FALSE(lb.key_due(9.0));  // not slow: never a key
  int refreshed_at = -1;
  for (int i = 1; i < 100; ++i) {
    truth.push_back(mvnav::compose(truth.back(), step));
    const mvnav::PlanarStep one = fit(mvnav::Pose2{step.x_m * 0.5, 0.0, 0.0}, 0.25);  // reads half
    const int d = lb.baseline(one);
    // The kept frames up to 12, then the key (frame 0) until it is 16 px back, then 12 again.
    CHECK(d == (i < 2 ? 0 : i <= 64 ? i : 12));
    mvnav::PlanarStep out = one;
    if (i > 12 && refreshed_at < 0) {
      // Against the key (frame 0): the long fit's exact motion gives the exact step and pose.
      CHECK(d == i);
      const mvnav::Pose2 t = mvnav::compose(truth[static_cast<std::size_t>(i - d)].inverse(), truth.back());
      REQUIRE(lb.step(d, fit(t, 0.25 * d), one, out));
      CHECK(out.forward_m == Approx(step.x_m).epsilon(0.01));
    } else {
      out = fit(step, 0.25);  // measured elsewhere: the true step
    }
    lb.record(mvnav::compose(truth[truth.size() - 2], mvnav::Pose2{out.forward_m, out.lateral_m, out.yaw_rad}), 0.25);
    if (refreshed_at < 0 && lb.key_due(0.25)) refreshed_at = i;
  }
  CHECK(refreshed_at == 64);  // 16 px of motion since the key: 64 frames of 0.25 px
  CHECK(lb.key_frames_back() == 100);
  CHECK(lb.baseline(fit(step, 0.25)) == 12);  // a key 25 px back is left: the longest kept
  lb.hold_key();
  CHECK(lb.key_frames_back() == 1);
  CHECK(lb.baseline(fit(step, 0.25)) == 12);  // the kept frames reach further than the new key
  for (int k = 0; k < 12; ++k) lb.record(truth.back(), 0.25);
  CHECK(lb.baseline(fit(step, 0.25)) == 13);
  // A fast step: the kept frames reach the target, the key is not used.
  lb.record(truth.back(), 7.5);
  CHECK(lb.baseline(fit(step, 0.25)) == 3);  // 0.25 + 7.5 + 0.25 px
  // A step of unknown size ends the key; so do drop_key() and reset().
  lb.record(truth.back(), std::nan(""));
  CHECK(lb.key_frames_back() == 0);
  lb.hold_key();
  lb.drop_key();
  CHECK(lb.key_frames_back() == 0);
  lb.hold_key();
  lb.reset();
  CHECK(lb.key_frames_back() == 0);
  CHECK(lb.history() == 0);
  // A key is dropped once it is max_key_age_frames old.
  mvnav::LongBaselineParams young;
  young.max_key_age_frames = 20;
  mvnav::LongBaseline aging(young);
  aging.record(truth.back(), 0.25);
  aging.hold_key();
  for (int k = 1; k < 20; ++k) aging.record(truth.back(), 0.1);
  CHECK(aging.key_frames_back() == 20);
  CHECK(aging.key_due(0.1));  // its last frame: a new one is due
  aging.record(truth.back(), 0.1);
  CHECK(aging.key_frames_back() == 0);
  mvnav::LongBaselineParams bad;
  bad.key_refresh_motion_px = 4.0;  // below the target
  CHECK_THROWS_AS(mvnav::LongBaseline(bad), mvnav::ConfigError);
}

TEST_CASE("long baseline: a long measurement that disagrees with the one-frame fit is refused", "[core][long_baseline]") {
  mvnav::LongBaseline lb;
  const mvnav::Pose2 step{0.001, 0.0, 0.0};
  mvnav::Pose2 pose{};
  for (int k = 0; k < 12; ++k) lb.record(pose = mvnav::compose(pose, step), 1.0);
  const mvnav::PlanarStep one = fit(step, 1.0);
  mvnav::PlanarStep out;
  // 4 frames back: truly 4 mm; a match one brick period away reads 4 mm + 3 cm.
  CHECK(lb.step(4, fit({0.004, 0.0, 0.0}, 4.0), one, out));
  CHECK_FALSE(lb.step(4, fit({0.034, 0.0, 0.0}, 4.0), one, out));
  CHECK_FALSE(lb.step(4, fit({0.004, 0.0, 0.01}, 4.0), one, out));  // 0.57 deg of turn from nowhere
  CHECK_FALSE(lb.step(4, fit({0.004, 0.0, 0.0}, 4.0, 5), one, out));  // too few inliers
  mvnav::LongBaselineParams bad;
  bad.max_frames = 16;
  CHECK_THROWS_AS(mvnav::LongBaseline(bad), mvnav::ConfigError);
  bad = {};
  bad.intra_anchor_motion_px = -1.0;
  CHECK_THROWS_AS(mvnav::LongBaseline(bad), mvnav::ConfigError);
}

TEST_CASE("long baseline: an anchor measured over poor B-frames corrects what they carried", "[core][long_baseline]") {
  // A turn of 1.5 deg a frame; the two B-frames before the anchor under-read it (0.3 deg each).
  const double deg = std::numbers::pi / 180.0;
  const mvnav::Pose2 step{0.0, 0.0, 1.5 * deg}, poor{0.0, 0.0, 0.3 * deg};
  mvnav::LongBaseline lb;
  mvnav::Pose2 pose{};
  for (int k = 0; k < 6; ++k) lb.record(pose = mvnav::compose(pose, step), 10.0);
  const mvnav::Pose2 key = pose;
  for (int k = 0; k < 2; ++k) lb.record(pose = mvnav::compose(pose, poor), 10.0);
  const mvnav::PlanarStep seed = fit(poor, 2.0);  // what the B-frames carried
  const mvnav::Pose2 truth{0.0, 0.0, 4.5 * deg};  // key -> anchor, 3 frames
  mvnav::PlanarStep out;
  // Most of the field agrees (90 of 100 blocks): taken although the seed predicts far less,
  // and the anchor's step brings the pose to key * truth.
  REQUIRE(lb.anchor_step(3, fit(truth, 30.0, 90), seed, 100, out));
  const mvnav::Pose2 end = mvnav::compose(pose, mvnav::Pose2{out.forward_m, out.lateral_m, out.yaw_rad});
  CHECK(end.yaw_rad == Approx(mvnav::compose(key, truth).yaw_rad).margin(1e-12));
  CHECK(out.yaw_rad == Approx(3.9 * deg).margin(1e-12));  // 4.5 - 0.3 - 0.3
  CHECK(out.model_motion_px == Approx(10.0));
  // Without a consensus it must agree with the carried motion within half of it.
  CHECK_FALSE(lb.anchor_step(3, fit(truth, 30.0, 55), seed, 100, out));
  CHECK(lb.anchor_step(3, fit({0.0, 0.0, 1.0 * deg}, 30.0, 40), fit({0.0, 0.0, 0.4 * deg}, 2.0), 100, out));
  CHECK_FALSE(lb.anchor_step(3, fit(truth, 30.0, 15), seed, 16, out));  // fewer than min_inliers
  CHECK_FALSE(lb.anchor_step(9, fit(truth, 30.0, 90), seed, 100, out));  // beyond the history
  // What the B-frames carry on after the anchor: the anchor span's mean step.
  mvnav::PlanarOdometry odo(mvnav::CameraSetup{});
  mvnav::PlanarStep big = fit({0.0, 0.0, 3.9 * deg}, 30.0);
  odo.apply(big);
  odo.carry(mvnav::step_fraction(fit(truth, 30.0), 3));
  mvnav::PlanarStep intra;
  intra.status = mvnav::PlanarStatus::kIntraFrame;
  CHECK(odo.apply(intra).yaw_rad == Approx(1.5 * deg).margin(1e-12));
  CHECK(odo.turn_rad() == Approx(5.4 * deg).margin(1e-12));
}
