// CliffSession, mvnav-cliff's run in the library: the CSV header and one row per decision,
// the robot's log row before each frame's, the caller told of each decision; the endings:
// the input's end, the first PANIC with stop_on_panic, an interrupt (the robot stopped
// first), a loss (the LOST row, the source's error).
#include "catch.hpp"
#include "sliding_clip.hpp"
#include "test_media.hpp"

#include "mvnav/av/cliff_session.hpp"
#include "mvnav/av/ffmpeg_log.hpp"
#include "mvnav/av/mv_encoder.hpp"
#include "mvnav/cliff_watch.hpp"

#include <atomic>
#include <cmath>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace {

using End = mvnav::av::CliffRunOutcome::End;

std::string tmp(const std::string& name) { return std::string(MVNAV_TEST_TMP_DIR) + "/cliffsession_" + name; }

std::string make_clip(const std::string& name, int frames) { return mvnav::testing::sliding_floor_clip(tmp(name), frames); }

/// Keeps a log row per frame and counts stops.
struct LoggingRobot final : mvnav::WatchedRobot {
  int halts = 0;
  int panic_stops = 0;
  void service() override {}
  bool commanded_forward() const override { return true; }
  bool panic_stop(double) override {
    ++panic_stops;
    return false;
  }
  void start_driving() override {}
  void stop() noexcept override { ++halts; }
  std::string log_row(std::int64_t frame, double, const mvnav::VOdometry&) const override {
    return "robot " + std::to_string(frame);
  }
};

std::unique_ptr<mvnav::av::CliffSession> session(const std::string& clip) {
  mvnav::av::set_ffmpeg_log_quiet(true);
  mvnav::av::LiveOptions lo;
  lo.lossless_files = true;
  return std::make_unique<mvnav::av::CliffSession>(std::make_unique<mvnav::av::LiveSource>(clip, lo),
                                                   mvnav::CameraSetup{}, mvnav::CliffWatchParams{});
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

}  // namespace

TEST_CASE("CliffSession: a row per decision, the robot's log beside it, to the input's end", "[av][cliff-session]") {
  auto s = session(make_clip("rows.mp4", 20));
  std::ostringstream csv, log;
  std::vector<std::string> rows;
  mvnav::av::CliffRunOptions o;
  o.csv = &csv;
  o.robot_log = &log;  // without a robot: no log rows
  o.on_decision = [&](const mvnav::av::CliffDecision& d) {
    CHECK_FALSE(d.stall);
    rows.push_back(mvnav::format_cliff_row(d.frame, d.time_s, d.motion, *d.event.report, d.event.latency_ms));
  };
  const mvnav::av::CliffRunOutcome end = s->run(o);
  CHECK(end.end == End::kEnded);
  const std::vector<std::string> got = lines_of(csv.str());
  REQUIRE(got.size() == 21);
  CHECK(got[0] == mvnav::cliff_csv_header());
  CHECK(std::vector<std::string>(got.begin() + 1, got.end()) == rows);
  CHECK(log.str().empty());
  CHECK(s->watch().counts().frames == 20);
  CHECK(s->stats().frames_dropped == 0);
}

TEST_CASE("CliffSession: stop_on_panic ends at the first PANIC, the robot's rows come with the frames",
          "[av][cliff-session]") {
  // The floor stops dead within a frame after 10 frames of driving: no forward motion while
  // the robot says it drives is PANIC ("view lost", fail-safe).
  const std::string clip = mvnav::testing::sliding_floor_clip(tmp("panic_stop.mp4"), 20, 10);
  LoggingRobot robot;
  auto whole = session(clip);
  std::ostringstream log;
  mvnav::av::CliffRunOptions o;
  o.robot = &robot;
  o.robot_log = &log;
  REQUIRE(whole->run(o).end == End::kEnded);
  const std::int64_t first = whole->watch().counts().first_panic_frame;
  REQUIRE(first >= 0);
  CHECK(first >= 10);  // at the stop, not while it drove
  const std::vector<std::string> logged = lines_of(log.str());
  REQUIRE(logged.size() == 20);
  CHECK(logged.front() == "robot 0");
  CHECK(logged.back() == "robot 19");

  auto s = session(clip);
  std::ostringstream csv;
  o.csv = &csv;
  o.robot_log = nullptr;
  o.stop_on_panic = true;
  const mvnav::av::CliffRunOutcome end = s->run(o);
  CHECK(end.end == End::kPanic);
  CHECK(end.report.panic);
  CHECK(end.report.frame_index == first);
  CHECK(lines_of(csv.str()).size() == static_cast<std::size_t>(first + 2));  // header and rows up to the PANIC
  CHECK(robot.halts == 0);
}

TEST_CASE("CliffSession: an interrupt stops the robot, then ends the run", "[av][cliff-session]") {
  auto s = session(make_clip("interrupt.mp4", 20));
  LoggingRobot robot;
  std::atomic<bool> interrupt{false};
  mvnav::av::CliffRunOptions o;
  o.robot = &robot;
  o.interrupt = &interrupt;
  int decisions = 0;
  o.on_decision = [&](const mvnav::av::CliffDecision&) {
    ++decisions;
    interrupt.store(true);
  };
  CHECK(s->run(o).end == End::kInterrupted);
  CHECK(decisions == 1);
  CHECK(robot.halts == 1);
}

TEST_CASE("CliffSession: a lost input ends with the LOST row and the source's error", "[av][cliff-session]") {
  const std::string cut = tmp("cut.avi");
  mvnav::testing::write_truncated_copy(make_clip("whole.avi", 40), cut, 0.5);
  auto s = session(cut);
  std::ostringstream csv;
  mvnav::av::CliffRunOptions o;
  o.csv = &csv;
  const mvnav::av::CliffRunOutcome end = s->run(o);
  REQUIRE(end.end == End::kLost);
  CHECK_THROWS_AS(std::rethrow_exception(end.error), mvnav::av::StreamLost);
  const std::vector<std::string> got = lines_of(csv.str());
  const std::int64_t frames = s->watch().counts().frames;
  REQUIRE(frames > 0);
  REQUIRE(got.size() == static_cast<std::size_t>(frames + 2));
  CHECK_THAT(got.back(), Catch::Matchers::StartsWith(std::to_string(s->frame().field.frame_index() + 1) + ","));
  CHECK_THAT(got.back(), Catch::Matchers::Contains(",LOST,") && Catch::Matchers::Contains(",1,PANIC,input lost,"));
}
