// FieldInput and OdometryJob on the live path (LiveSource), as a camera is read: a file read
// through it gives the same fields, pictures and odometry rows as read directly; the frame
// and duration limits end either early; a missing camera is an IoError naming the device.
#include "catch.hpp"
#include "read_all.hpp"
#include "test_media.hpp"

#include "mvnav/av/ffmpeg_log.hpp"
#include "mvnav/av/field_input.hpp"
#include "mvnav/av/odometry_job.hpp"
#include "mvnav/error.hpp"

#include <filesystem>
#include <string>
#include <vector>

namespace {

constexpr int kFrames = 20;

std::string clip() {
  const std::string path = std::string(MVNAV_TEST_TMP_DIR) + "/field_input_live.mp4";
  if (!std::filesystem::exists(path)) mvnav::testing::write_test_video(path, "mpeg4", 320, 240, kFrames);
  return path;
}


mvnav::av::FieldInputOptions live_options() {
  mvnav::av::FieldInputOptions o;
  o.live = mvnav::av::LiveOptions{};
  return o;
}

}  // namespace

TEST_CASE("FieldInput through LiveSource gives a file's fields and pictures", "[av][field_input][live]") {
  mvnav::av::set_ffmpeg_log_quiet(true);
  mvnav::av::FieldInput plain(clip(), mvnav::av::FieldInputOptions{});
  mvnav::av::FieldInput live(clip(), live_options());
  CHECK_FALSE(plain.is_live());
  CHECK(live.is_live());
  CHECK(live.is_video());
  CHECK(live.live() != nullptr);
  CHECK(live.codec_name() == plain.codec_name());
  CHECK(live.width_px() == plain.width_px());
  CHECK(live.frame_rate_hz() == Approx(plain.frame_rate_hz()));
  const ReadFields a = read_all(plain), b = read_all(live);
  REQUIRE(a.fields.size() == static_cast<std::size_t>(kFrames));
  REQUIRE(b.fields.size() == a.fields.size());
  for (std::size_t i = 0; i < a.fields.size(); ++i) {
    INFO("frame " << i);
    CHECK(b.fields[i] == a.fields[i]);
    CHECK(b.lumas[i].pixels == a.lumas[i].pixels);
  }
  CHECK(live.progress().frames_done == kFrames);
}

TEST_CASE("FieldInput's frame and duration limits end a run early", "[av][field_input][live]") {
  mvnav::av::set_ffmpeg_log_quiet(true);
  for (const bool through_live : {false, true}) {
    INFO("live " << through_live);
    mvnav::av::FieldInputOptions o = through_live ? live_options() : mvnav::av::FieldInputOptions{};
    o.max_frames = 7;
    mvnav::av::FieldInput in(clip(), o);
    CHECK(read_all(in).fields.size() == 7);
    mvnav::av::FieldInputOptions d = through_live ? live_options() : mvnav::av::FieldInputOptions{};
    mvnav::av::FieldInput probe(clip(), d);
    const ReadFields all = read_all(probe);
    d.max_duration_s = all.fields.at(5).time_s();  // frames 0..4 start before it
    mvnav::av::FieldInput timed(clip(), d);
    CHECK(read_all(timed).fields.size() == 5);
  }
  mvnav::av::FieldInputOptions bad;
  bad.max_frames = -1;
  CHECK_THROWS_AS(mvnav::av::FieldInput(clip(), bad), mvnav::ConfigError);
}

TEST_CASE("FieldInput refuses a missing camera naming the device", "[av][field_input][live]") {
  mvnav::av::set_ffmpeg_log_quiet(true);
  CHECK(mvnav::av::FieldInput::is_device_path("/dev/video99"));
  CHECK_FALSE(mvnav::av::FieldInput::is_device_path("/dev/stdin"));
  CHECK_FALSE(mvnav::av::FieldInput::is_device_path("/dev/fd/3"));
  CHECK_FALSE(mvnav::av::FieldInput::is_device_path("run.mp4"));
  CHECK_THROWS_AS(mvnav::av::FieldInput("/dev/video99", 1), mvnav::IoError);
  CHECK_THROWS_WITH(mvnav::av::FieldInput("/dev/video99", 1), Catch::Matchers::Contains("camera '/dev/video99' does not exist"));
}

TEST_CASE("OdometryJob gives the same rows from a file read live", "[av][odometry_job][live]") {
  mvnav::av::set_ffmpeg_log_quiet(true);
  const auto camera = [](int, int) { return mvnav::CameraSetup{}; };
  std::vector<std::vector<mvnav::OdometryRow>> rows;
  for (const bool through_live : {false, true}) {
    mvnav::av::OdometryJobParams p;
    p.output.clear();
    p.keep_rows = true;
    if (through_live) p.input = live_options();
    mvnav::av::OdometryJob job(clip(), camera, p);
    int hooked = 0;
    job.run([&hooked](const mvnav::OdometryRunFrame&, const mvnav::GrayImage& picture) {
      hooked += picture.pixels.empty() ? 0 : 1;
    });
    job.commit();
    CHECK(hooked == kFrames);
    CHECK(job.result().frames() == kFrames);
    CHECK(job.summary().find(std::to_string(kFrames) + " frames (") != std::string::npos);
    rows.push_back(job.rows());
  }
  REQUIRE(rows[0].size() == static_cast<std::size_t>(kFrames));
  REQUIRE(rows[1].size() == rows[0].size());
  for (std::size_t i = 0; i < rows[0].size(); ++i) {
    INFO("row " << i);
    CHECK(rows[1][i].frame == rows[0][i].frame);
    CHECK(rows[1][i].time_s == rows[0][i].time_s);
    CHECK(rows[1][i].step_m == rows[0][i].step_m);
    CHECK(rows[1][i].pose.x_m == rows[0][i].pose.x_m);
    CHECK(rows[1][i].pose.yaw_rad == rows[0][i].pose.yaw_rad);
  }
}

TEST_CASE("OdometryJob refuses what check_input refuses before opening its outputs", "[av][odometry_job]") {
  mvnav::av::set_ffmpeg_log_quiet(true);
  const std::string out = std::string(MVNAV_TEST_TMP_DIR) + "/job_refused.csv";
  std::filesystem::remove(out);
  mvnav::av::OdometryJobParams p;
  p.output = out;
  p.check_input = [](const mvnav::av::FieldInput&) { throw mvnav::ConfigError("refused"); };
  CHECK_THROWS_AS(mvnav::av::OdometryJob(clip(), [](int, int) { return mvnav::CameraSetup{}; }, p), mvnav::ConfigError);
  CHECK_FALSE(std::filesystem::exists(out));
  CHECK_FALSE(std::filesystem::exists(out + ".part"));
}
