// LiveCliffWatch, a CliffWatch on a live source, with a recording robot: on a file read frame
// by frame, one decision per frame equal to the CliffWatch's on the decoded fields; the robot
// serviced every frame, started once, stopped on PANIC; a truncated file is a loss that stops
// the robot and hands back the source's error; the interrupt ends the watch; and the recording
// of a live source (record.hpp) keeps what it read.
#include "catch.hpp"
#include "sliding_clip.hpp"
#include "test_media.hpp"

#include "mvnav/av/ffmpeg_log.hpp"
#include "mvnav/av/live_cliff_watch.hpp"
#include "mvnav/av/live_source.hpp"
#include "mvnav/av/mv_encoder.hpp"
#include "mvnav/av/mv_source.hpp"
#include "mvnav/av/record.hpp"
#include "mvnav/cliff_watch.hpp"
#include "mvnav/error.hpp"

#include <atomic>
#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

namespace {

using mvnav::av::LiveCliffEvent;
using Kind = LiveCliffEvent::Kind;

std::string tmp(const std::string& name) { return std::string(MVNAV_TEST_TMP_DIR) + "/cliffwatch_" + name; }

std::string make_clip(const std::string& name, int frames) { return mvnav::testing::sliding_floor_clip(tmp(name), frames); }

/// Records what the watch asked of it.
struct FakeRobot final : mvnav::WatchedRobot {
  int services = 0;
  int starts = 0;
  int stops = 0;
  int halts = 0;  // stop() calls (an interrupted run)
  bool forward = false;
  bool estop = false;
  double near_view_m = 0.0;
  void service() override { ++services; }
  bool commanded_forward() const override { return forward; }
  bool panic_stop(double near_view) override {
    ++stops;
    near_view_m = near_view;
    return estop;
  }
  void start_driving() override { ++starts; }
  void stop() noexcept override { ++halts; }
};

mvnav::av::LiveOptions lossless() {
  mvnav::av::LiveOptions o;
  o.lossless_files = true;
  return o;
}

}  // namespace

TEST_CASE("LiveCliffWatch: a file frame by frame gives the CliffWatch's decisions, robot serviced",
          "[av][cliff-watch]") {
  mvnav::av::set_ffmpeg_log_quiet(true);
  const std::string clip = make_clip("fwd.mp4", 25);
  mvnav::av::LiveSource live(clip, lossless());
  REQUIRE(live.lossless());
  const mvnav::CameraSetup setup{};
  mvnav::CliffWatch watch(setup, {});
  FakeRobot robot;
  mvnav::av::LiveCliffWatch loop(live, watch, &robot);
  // The oracle: the same fields decoded directly, through a CliffWatch of their own.
  mvnav::CliffWatch oracle(setup, {});
  auto src = mvnav::av::MvSource::open(clip);
  mvnav::MotionField field;
  mvnav::PrecipiceContext ctx;
  ctx.frame_period_s = 0.1;
  int frames = 0;
  for (LiveCliffEvent e = loop.next(); e.kind != Kind::kEnd; e = loop.next()) {
    REQUIRE(e.kind == Kind::kFrame);
    REQUIRE(src.next(field));
    INFO("frame " << field.frame_index());
    const mvnav::OdometryStep& want = oracle.estimate(field);
    const mvnav::PrecipiceReport& r = oracle.decide(ctx);
    CHECK(e.step->forward_m == want.forward_m);
    CHECK(e.report->frame_index == r.frame_index);
    CHECK(e.report->state == r.state);
    CHECK(e.report->reason == r.reason);
    CHECK(loop.frame().field.frame_index() == r.frame_index);
    CHECK(e.latency_ms >= 0.0);
    ++frames;
  }
  CHECK_FALSE(src.next(field));
  CHECK(frames == 25);
  CHECK(watch.counts().frames == 25);
  CHECK(watch.odometry().distance_m() > 0.0);  // content sliding down reads as forward motion
  CHECK(robot.services == 25);
  CHECK(robot.starts == (oracle.counts().first_panic_frame == 0 ? 0 : 1));
  CHECK(robot.stops == oracle.counts().panics);
  const mvnav::av::LiveCliffStats st = loop.stats();
  CHECK(st.frames_dropped == 0);
  CHECK(st.latency_median_ms <= st.latency_p95_ms);
  CHECK(st.latency_p95_ms <= st.latency_max_ms);
}

TEST_CASE("LiveCliffWatch: a truncated file is a loss: the robot stops, the source's error comes back",
          "[av][cliff-watch]") {
  mvnav::av::set_ffmpeg_log_quiet(true);
  const std::string cut = tmp("cut.avi");
  mvnav::testing::write_truncated_copy(make_clip("whole.avi", 40), cut, 0.5);
  mvnav::av::LiveSource live(cut, lossless());
  mvnav::CliffWatch watch(mvnav::CameraSetup{}, {});
  FakeRobot robot;
  robot.forward = true;
  robot.estop = true;
  mvnav::av::LiveCliffWatch loop(live, watch, &robot);
  LiveCliffEvent e = loop.next();
  int frames = 0;
  for (; e.kind == Kind::kFrame; e = loop.next()) {
    ++frames;
    if (e.report->panic) CHECK(e.emergency_stop);
  }
  REQUIRE(e.kind == Kind::kLost);
  CHECK(frames > 0);
  CHECK(robot.stops >= 1);
  CHECK(robot.near_view_m == watch.near_view_m());
  CHECK_THROWS_AS(std::rethrow_exception(e.error), mvnav::av::StreamLost);
}

TEST_CASE("LiveCliffWatch: the interrupt flag ends the watch", "[av][cliff-watch]") {
  mvnav::av::set_ffmpeg_log_quiet(true);
  mvnav::av::LiveSource live(make_clip("fwd.mp4", 25), lossless());
  mvnav::CliffWatch watch(mvnav::CameraSetup{}, {});
  std::atomic<bool> interrupt{false};
  mvnav::av::LiveCliffWatch loop(live, watch, nullptr, false, &interrupt);
  CHECK(loop.next().kind == Kind::kFrame);
  interrupt.store(true);
  CHECK(loop.next().kind == Kind::kEnd);
  CHECK(watch.counts().frames == 1);
}

TEST_CASE("record: every frame to the caller, the video complete, --seconds and a loss end it",
          "[av][record]") {
  mvnav::av::set_ffmpeg_log_quiet(true);
  const std::string clip = make_clip("fwd.mp4", 25);
  const auto recording = [&](const std::string& in, const std::string& out, double seconds, int& frames) {
    mvnav::av::LiveOptions o = lossless();
    o.force_reencode = true;
    o.encoder.output_path = out;
    mvnav::av::LiveSource live(in, o);
    frames = 0;
    return mvnav::av::record(live, {seconds, nullptr}, [&](const mvnav::av::LiveFrame&) { ++frames; });
  };
  int frames = 0;
  CHECK(recording(clip, tmp("rec.mp4"), 0.0, frames).lost.empty());
  CHECK(frames == 25);
  auto src = mvnav::av::MvSource::open(tmp("rec.mp4"));
  mvnav::MotionField f;
  int decoded = 0;
  while (src.next(f)) ++decoded;
  CHECK(decoded == 25);
  CHECK_FALSE(std::filesystem::exists(tmp("rec.mp4") + ".part"));
  CHECK(recording(clip, tmp("rec_half.mp4"), 0.5, frames).lost.empty());
  CHECK(frames >= 6);  // 0 .. 0.5 s of stream time (the last one may round past it)
  CHECK(frames <= 7);
  const std::string cut = tmp("rec_cut_in.avi");
  mvnav::testing::write_truncated_copy(make_clip("whole.avi", 40), cut, 0.5);
  const mvnav::av::RecordResult lost = recording(cut, tmp("rec_cut.mp4"), 0.0, frames);
  CHECK_FALSE(lost.lost.empty());
  CHECK(frames > 0);
  CHECK(std::filesystem::exists(tmp("rec_cut.mp4")));
}
