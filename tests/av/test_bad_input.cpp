// Bad input is refused with a clear error naming the file, never a crash or empty fields.
#include "catch.hpp"

#include "mvnav/av/ffmpeg_log.hpp"
#include "mvnav/av/image_io.hpp"
#include "mvnav/av/mv_encoder.hpp"
#include "mvnav/av/mv_source.hpp"
#include "mvnav/error.hpp"
#include "test_media.hpp"

#include <filesystem>
#include <fstream>

namespace {
std::string tmp(const std::string& name) { return std::string(MVNAV_TEST_TMP_DIR) + "/" + name; }

void drain(const std::string& path) {
  auto src = mvnav::av::MvSource::open(path);
  mvnav::MotionField f;
  while (src.next(f)) {
  }
}
}  // namespace

TEST_CASE("missing, empty and text files are refused naming the file", "[av][bad-input]") {
  mvnav::av::set_ffmpeg_log_quiet(true);
  CHECK_THROWS_WITH(mvnav::av::MvSource::open(tmp("does-not-exist.mp4")),
                    Catch::Contains("does-not-exist.mp4") && Catch::Contains("No such file"));
  const std::string empty = tmp("empty.mp4");
  std::ofstream(empty).close();
  CHECK_THROWS_AS(mvnav::av::MvSource::open(empty), mvnav::Error);
  CHECK_THROWS_WITH(mvnav::av::MvSource::open(empty), Catch::Contains("empty.mp4"));
  const std::string text = tmp("notes.mp4");
  std::ofstream(text) << "this is a text file, not a video\n";
  CHECK_THROWS_WITH(mvnav::av::MvSource::open(text), Catch::Contains("notes.mp4"));
}

TEST_CASE("codecs whose decoder cannot export vectors are refused, saying so", "[av][bad-input]") {
  for (const std::string enc : {"libx265", "mjpeg"}) {
    DYNAMIC_SECTION(enc) {
      const std::string path = tmp("refused_" + enc + ".mkv");
      mvnav::testing::write_test_video(path, enc, 128, 96, 5);
      CHECK_THROWS_AS(mvnav::av::MvSource::open(path), mvnav::DecodeError);
      CHECK_THROWS_WITH(mvnav::av::MvSource::open(path), Catch::Contains("cannot export motion vectors"));
    }
  }
  CHECK(mvnav::av::codec_exports_motion_vectors("h264"));
  CHECK_FALSE(mvnav::av::codec_exports_motion_vectors("hevc"));
  CHECK_FALSE(mvnav::av::codec_exports_motion_vectors("vp9"));
  CHECK_FALSE(mvnav::av::codec_exports_motion_vectors("av1"));
}

TEST_CASE("a truncated video is an error, not a short clean run", "[av][bad-input]") {
  const std::string full = tmp("full.mp4");
  mvnav::testing::write_test_video(full, "mpeg4", 160, 128, 30);
  drain(full);  // the complete file reads cleanly
  const std::string cut = tmp("truncated.mp4");
  mvnav::testing::write_truncated_copy(full, cut, 0.6);
  CHECK_THROWS_AS(drain(cut), mvnav::Error);
  CHECK_THROWS_WITH(drain(cut), Catch::Contains("truncated.mp4"));
  // The same with the index at the front (a streamable file cut short).
  const std::string avi = tmp("full.avi");
  mvnav::testing::write_test_video(avi, "mpeg4", 160, 128, 30);
  const std::string avi_cut = tmp("truncated.avi");
  mvnav::testing::write_truncated_copy(avi, avi_cut, 0.5);
  CHECK_THROWS_AS(drain(avi_cut), mvnav::Error);
}

TEST_CASE("a decoder failure names the file, the frame and what was wrong", "[av][bad-input]") {
  mvnav::av::set_ffmpeg_log_quiet(true);
  const std::string good = tmp("good_h263.avi");
  mvnav::testing::write_test_video(good, "h263", 176, 144, 10);
  drain(good);
  // FFmpeg's h263 decoder rejects a damaged picture header with -1, which av_strerror
  // reads as EPERM ("Operation not permitted").
  const std::string bad = tmp("damaged_h263.avi");
  mvnav::testing::write_damaged_avi_copy(good, bad, 4);
  CHECK_THROWS_AS(drain(bad), mvnav::DecodeError);
  CHECK_THROWS_WITH(drain(bad), Catch::Matches("'.*damaged_h263\\.avi': cannot decode frame [0-9]+: Invalid data "
                                               "found when processing input"));
}

TEST_CASE("unreadable images are refused naming the file", "[av][bad-input]") {
  CHECK_THROWS_AS(mvnav::av::read_image_gray(tmp("no-such.png")), mvnav::IoError);
  const std::string text = tmp("text.png");
  std::ofstream(text) << "not a png";
  CHECK_THROWS_AS(mvnav::av::read_image_gray(text), mvnav::FormatError);
  CHECK_THROWS_WITH(mvnav::av::read_image_gray(text), Catch::Contains("text.png"));
}

TEST_CASE("PNG round trip through libavcodec", "[av]") {
  mvnav::GrayImage img(37, 21);
  for (int y = 0; y < 21; ++y)
    for (int x = 0; x < 37; ++x) img.at(x, y) = static_cast<std::uint8_t>((x * 7 + y * 13) & 0xff);
  const std::string path = tmp("round.png");
  mvnav::av::write_png_gray(path, img);
  const auto back = mvnav::av::read_image_gray(path);
  CHECK(back.width_px == 37);
  CHECK(back.height_px == 21);
  CHECK(back.pixels == img.pixels);
  const auto brick = mvnav::av::read_image_gray(std::string(MVNAV_TESTDATA_DIR) + "/textures/brick.png");
  CHECK(brick.width_px > 0);
}

TEST_CASE("decoding ahead in a second thread gives the same frames and the same errors", "[av][bad-input]") {
  const std::string full = tmp("ahead.mp4");
  mvnav::testing::write_test_video(full, "mpeg4", 160, 128, 30);
  mvnav::av::SourceOptions ahead;
  ahead.decode_ahead_frames = 3;
  auto a = mvnav::av::MvSource::open(full);
  auto b = mvnav::av::MvSource::open(full, ahead);
  mvnav::MotionField fa, fb;
  mvnav::GrayImage la, lb;
  int frames = 0;
  while (a.next(fa, &la)) {
    REQUIRE(b.next(fb, (frames % 2 == 0) ? &lb : nullptr));  // luma asked for or not
    CHECK(fa.frame_index() == fb.frame_index());
    CHECK(fa.type() == fb.type());
    CHECK(fa.time_s() == fb.time_s());
    REQUIRE(fa.size() == fb.size());
    for (std::size_t i = 0; i < fa.size(); ++i) {
      CHECK(fa.vectors()[i].motion_x == fb.vectors()[i].motion_x);
      CHECK(fa.vectors()[i].motion_y == fb.vectors()[i].motion_y);
    }
    if (frames % 2 == 0) CHECK(la.pixels == lb.pixels);
    ++frames;
    CHECK(b.progress().frames_done == frames);
  }
  CHECK(frames == 30);
  CHECK_FALSE(b.next(fb, &lb));
  CHECK_FALSE(b.next(fb, &lb));
  // A truncated file: the error after the frames before it, naming the file.
  const std::string avi = tmp("ahead.avi");
  mvnav::testing::write_test_video(avi, "mpeg4", 160, 128, 30);
  const std::string cut = tmp("ahead_cut.avi");
  mvnav::testing::write_truncated_copy(avi, cut, 0.5);
  auto c = mvnav::av::MvSource::open(cut, ahead);
  int got = 0;
  CHECK_THROWS_WITH(([&] { while (c.next(fb)) ++got; }()), Catch::Contains("ahead_cut.avi"));
  CHECK(got > 0);
  auto d = mvnav::av::MvSource::open(cut);
  int inline_got = 0;
  CHECK_THROWS(([&] { while (d.next(fa)) ++inline_got; }()));
  CHECK(got == inline_got);
  // Destroyed while its thread waits for room: joins, no hang.
  { auto e = mvnav::av::MvSource::open(full, ahead); }
  ahead.decode_ahead_frames = -1;
  CHECK_THROWS_AS(mvnav::av::MvSource::open(full, ahead), mvnav::ConfigError);
}
