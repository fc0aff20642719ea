// The RGB video writer and write_png_rgb: what comes back out of the decoder is what went in.
#include "catch.hpp"

#include "mvnav/av/image_io.hpp"
#include "mvnav/av/mv_source.hpp"
#include "mvnav/av/video_writer.hpp"
#include "mvnav/error.hpp"

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace mvnav;

namespace {

std::string tmp(const std::string& name) { return std::string(MVNAV_TEST_TMP_DIR) + "/video_writer_" + name; }

/// A w x h RGB image: dark grey with a bright 16 x 16 square at x0 (moves per frame).
std::vector<std::uint8_t> frame_rgb(int w, int h, int x0) {
  std::vector<std::uint8_t> px(static_cast<std::size_t>(w * h * 3), 40);
  for (int y = 8; y < 24; ++y)
    for (int x = x0; x < x0 + 16; ++x)
      for (int c = 0; c < 3; ++c) px[static_cast<std::size_t>((y * w + x) * 3 + c)] = 220;
  return px;
}

double mean_luma(const GrayImage& g, int x0, int y0, int w, int h) {
  double s = 0;
  for (int y = y0; y < y0 + h; ++y)
    for (int x = x0; x < x0 + w; ++x) s += g.at(x, y);
  return s / (w * h);
}

}  // namespace

TEST_CASE("VideoWriter: the decoded video has the frames, size and content written", "[av][video_writer]") {
  for (const bool background : {true, false}) {
    const int w = 96, h = 48, n = 12;
    const std::string path = tmp(background ? "bg.mp4" : "fg.mp4");
    fs::remove(path);
    {
      av::VideoWriterOptions o;
      o.background = background;
      av::VideoWriter vw(path, w, h, o);
      for (int k = 0; k < n; ++k) {
        const auto px = frame_rgb(w, h, 4 + 5 * k);
        vw.write({w, h, px.data(), w * 3});
      }
      CHECK(vw.frames_written() == n);
      CHECK_FALSE(fs::exists(path));  // only "<path>.part" until finish()
      vw.finish();
    }
    REQUIRE(fs::exists(path));
    CHECK_FALSE(fs::exists(path + ".part"));
    auto src = av::MvSource::open(path);
    CHECK(src.width_px() == w);
    CHECK(src.height_px() == h);
    MotionField f;
    GrayImage luma;
    int frames = 0;
    while (src.next(f, &luma)) {
      REQUIRE(luma.width_px == w);
      REQUIRE(luma.height_px == h);
      const int x0 = 4 + 5 * frames;
      // The square is bright where it was drawn, the background dark (BT.601: 220 -> ~205, 40 -> ~50).
      CHECK(mean_luma(luma, x0 + 3, 11, 10, 10) > 180);
      CHECK(mean_luma(luma, 0, 30, w, 18) < 70);
      ++frames;
    }
    CHECK(frames == n);
  }
}

TEST_CASE("VideoWriter: an unfinished writer leaves no file, bad arguments are refused", "[av][video_writer]") {
  const std::string path = tmp("abandoned.mp4");
  fs::remove(path);
  {
    av::VideoWriter vw(path, 32, 32);
    const auto px = frame_rgb(32, 32, 0);
    vw.write({32, 32, px.data(), 96});
    CHECK(fs::exists(path + ".part"));
  }
  CHECK_FALSE(fs::exists(path));
  CHECK_FALSE(fs::exists(path + ".part"));
  CHECK_THROWS_AS(av::VideoWriter(tmp("odd.mp4"), 33, 32), ConfigError);
  CHECK_THROWS_AS(av::VideoWriter(tmp("noext"), 32, 32), ConfigError);
  CHECK_THROWS_AS(av::VideoWriter(std::string(MVNAV_TEST_TMP_DIR) + "/no/such/dir/x.mp4", 32, 32), IoError);
  av::VideoWriter vw(tmp("size.mp4"), 32, 32);
  const auto px = frame_rgb(64, 32, 0);
  CHECK_THROWS_AS(vw.write({64, 32, px.data(), 192}), ConfigError);
  CHECK_FALSE(fs::exists(tmp("size.mp4")));
}

TEST_CASE("write_png_rgb: decodes to the size and the colours' luma order", "[av][png]") {
  const int w = 30, h = 20;
  std::vector<std::uint8_t> px(static_cast<std::size_t>(w * h * 3), 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = &px[static_cast<std::size_t>((y * w + x) * 3)];
      p[x / 10] = 255;  // columns 0-9 red, 10-19 green, 20-29 blue
    }
  const std::string path = tmp("rgb.png");
  av::write_png_rgb(path, {w, h, px.data(), w * 3});
  CHECK_FALSE(fs::exists(path + ".part"));
  const GrayImage g = av::read_image_gray(path);
  REQUIRE(g.width_px == w);
  REQUIRE(g.height_px == h);
  // Luma weights: green 0.587 > red 0.299 > blue 0.114.
  CHECK(g.at(15, 10) > g.at(5, 10));
  CHECK(g.at(5, 10) > g.at(25, 10));
  CHECK(g.at(0, 0) == g.at(9, 19));
  CHECK_THROWS_AS(av::write_png_rgb(tmp("empty.png"), {0, 0, nullptr, 0}), ConfigError);
  CHECK_THROWS_AS(av::write_png_rgb(std::string(MVNAV_TEST_TMP_DIR) + "/no/such/dir/x.png", {w, h, px.data(), w * 3}),
                  IoError);
}
