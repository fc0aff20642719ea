// The live path: raw frames -> encoder -> decoder with vector export, zero frame delay.
#include "catch.hpp"

#include "mvnav/av/ffmpeg_log.hpp"
#include "mvnav/av/mv_encoder.hpp"
#include "mvnav/av/mv_source.hpp"
#include "mvnav/error.hpp"
#include "mvnav/texture_centroid.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <random>
#include <string>
#include <vector>

namespace {

/// A band-limited pattern (random sinusoids, wavelengths 7..40 px) evaluated exactly at
/// any point, so a frame shifted by a sub-pixel amount is exact, not interpolated.
class Pattern {
 public:
  explicit Pattern(unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> angle(0.0, 2 * std::numbers::pi), wl(7.0, 40.0), phase(0, 6.3);
    for (int i = 0; i < 40; ++i) {
      const double a = angle(rng), k = 2 * std::numbers::pi / wl(rng);
      waves_.push_back({k * std::cos(a), k * std::sin(a), phase(rng)});
    }
  }
  [[nodiscard]] double at(double x, double y) const {
    double s = 0.0;
    for (const auto& w : waves_) s += std::sin(w[0] * x + w[1] * y + w[2]);
    return 128.0 + 90.0 * s / std::sqrt(static_cast<double>(waves_.size()) / 2.0) / 2.0;
  }
  /// Frame whose content moved by (sx, sy) px from the pattern's origin.
  [[nodiscard]] mvnav::GrayImage frame(int w, int h, double sx, double sy) const {
    mvnav::GrayImage img(w, h);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        img.at(x, y) = static_cast<std::uint8_t>(std::clamp(std::lround(at(x + 0.5 - sx, y + 0.5 - sy)), 0L, 255L));
    return img;
  }

 private:
  std::vector<std::array<double, 3>> waves_;
};

double median(std::vector<double> v) {
  REQUIRE(!v.empty());
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

std::string tmp(const std::string& name) { return std::string(MVNAV_TEST_TMP_DIR) + "/" + name; }

}  // namespace

TEST_CASE("a known sub-pixel shift gives a median vector equal to it within 1/motion_scale", "[av][encoder]") {
  mvnav::av::set_ffmpeg_log_quiet(true);
  struct Case {
    std::string codec;
    int w, h;
    int expected_scale;
  };
  const Case cases[] = {{"mpeg4", 320, 240, 4},      {"h264", 320, 240, 4},      {"mpeg2video", 320, 240, 2},
                        {"h263", 320, 240, 2},       {"h263", 352, 288, 2}};
  const double sx = 1.25, sy = -0.75;  // content moves right and up each frame
  const Pattern pattern(11);
  for (const auto& c : cases) {
    DYNAMIC_SECTION(c.codec << " " << c.w << "x" << c.h) {
      mvnav::av::EncoderOptions o;
      o.codec = c.codec;
      o.width_px = c.w;
      o.height_px = c.h;
      o.quality = c.codec == "h264" ? 18 : 3;
      mvnav::av::MvEncoder enc(o);
      std::vector<double> mx, my;
      int scale = 0;
      for (int i = 0; i < 6; ++i) {
        const auto img = pattern.frame(c.w, c.h, sx * i, sy * i);
        const mvnav::MotionField& f = enc.encode(img.view());
        REQUIRE(f.frame_index() == i);  // zero delay: this very frame's field
        REQUIRE(f.width_px() == c.w);
        if (i == 0) {
          CHECK(f.type() == mvnav::PictureType::kI);
          CHECK(f.empty());
          continue;
        }
        CHECK(f.type() == mvnav::PictureType::kP);
        for (const auto& v : f.vectors()) {
          CHECK(v.source < 0);  // P only: past references
          scale = v.motion_scale;
          // Interior blocks only: at the border the reference block may leave the frame.
          if (v.dst_x < 32 || v.dst_y < 32 || v.dst_x > c.w - 32 || v.dst_y > c.h - 32) continue;
          mx.push_back(v.motion_px().x());
          my.push_back(v.motion_px().y());
        }
      }
      enc.finish();
      CHECK(scale == c.expected_scale);
      // The content sits at dst + motion in the reference: motion = -shift.
      CHECK(std::abs(median(mx) + sx) <= 1.0 / c.expected_scale + 1e-9);
      CHECK(std::abs(median(my) + sy) <= 1.0 / c.expected_scale + 1e-9);
      CHECK(enc.frames_encoded() == 6);
    }
  }
}

TEST_CASE("the encoded file decodes to the same fields the live path handed back", "[av][encoder]") {
  const Pattern pattern(3);
  for (const std::string codec : {"mpeg4", "h264"}) {
    DYNAMIC_SECTION(codec) {
      const std::string path = tmp("live_" + codec + ".mp4");
      std::filesystem::remove(path);
      mvnav::av::EncoderOptions o;
      o.codec = codec;
      o.output_path = path;
      std::vector<mvnav::MotionField> live;
      {
        mvnav::av::MvEncoder enc(o);
        for (int i = 0; i < 12; ++i) live.push_back(enc.encode(pattern.frame(320, 240, 0.5 * i, 2.0 * i).view()));
        CHECK_FALSE(std::filesystem::exists(path));  // only a finished file gets its name
        enc.finish();
      }
      REQUIRE(std::filesystem::exists(path));
      auto src = mvnav::av::MvSource::open(path);
      mvnav::MotionField f;
      std::size_t n = 0;
      while (src.next(f)) {
        REQUIRE(n < live.size());
        CHECK(f.type() == live[n].type());
        CHECK(f.vectors().size() == live[n].vectors().size());
        CHECK(std::equal(f.vectors().begin(), f.vectors().end(), live[n].vectors().begin(), live[n].vectors().end()));
        CHECK(f.time_s() == Approx(0.1 * static_cast<double>(n)).margin(1e-6));
        ++n;
      }
      CHECK(n == live.size());
      CHECK(src.frame_rate_hz() == Approx(10.0));
    }
  }
}

TEST_CASE("an encoder destroyed before finish() leaves no file behind", "[av][encoder]") {
  const std::string path = tmp("abandoned.mp4");
  std::filesystem::remove(path);
  {
    mvnav::av::EncoderOptions o;
    o.output_path = path;
    mvnav::av::MvEncoder enc(o);
    (void)enc.encode(Pattern(1).frame(320, 240, 0, 0).view());
  }
  CHECK_FALSE(std::filesystem::exists(path));
  CHECK_FALSE(std::filesystem::exists(path + ".part"));
}

TEST_CASE("long runs stay P-only: no scene-cut or GOP I-frames", "[av][encoder]") {
  const Pattern pattern(5);
  mvnav::av::EncoderOptions o;
  o.codec = "mpeg4";
  o.width_px = 96;
  o.height_px = 64;
  mvnav::av::MvEncoder enc(o);
  int intra = 0;
  for (int i = 0; i < 700; ++i) {
    // A hard cut every 100 frames would trigger scene-cut I-frames if they were on.
    const auto img = pattern.frame(96, 64, (i / 100) * 37.0 + 0.25 * i, 0.0);
    if (enc.encode(img.view()).type() == mvnav::PictureType::kI) ++intra;
  }
  CHECK(intra == 1);
}

TEST_CASE("encoder options are validated with messages naming the field", "[av][encoder]") {
  mvnav::av::EncoderOptions o;
  o.codec = "vp9";
  CHECK_THROWS_WITH(o.validate(), Catch::Contains("codec 'vp9'"));
  o = {};
  o.width_px = 15;
  CHECK_THROWS_WITH(o.validate(), Catch::Contains("frame size"));
  o = {};
  o.frame_rate_hz = 0;
  CHECK_THROWS_AS(o.validate(), mvnav::ConfigError);
  o = {};
  o.codec = "mpeg1video";
  CHECK_THROWS_WITH(o.validate(), Catch::Contains("zero frame delay"));
  o = {};
  o.quality = 40;
  CHECK_THROWS_WITH(o.validate(), Catch::Contains("quality"));
  mvnav::av::EncoderOptions ok;
  mvnav::av::MvEncoder enc(ok);
  mvnav::GrayImage wrong(160, 120);
  CHECK_THROWS_WITH(enc.encode(wrong.view()), Catch::Contains("160x120"));
}

TEST_CASE("codec options: unknown keys and out-of-range subq are refused, valid ones open", "[av][encoder]") {
  mvnav::av::EncoderOptions o;
  o.width_px = 64;
  o.height_px = 48;
  o.codec_options = "cmp=satd:subcmp=satd";
  CHECK_NOTHROW(mvnav::av::MvEncoder(o));
  o.codec_options = "preme=2";  // the mpeg4 private option is mepre
  CHECK_THROWS_WITH(mvnav::av::MvEncoder(o), Catch::Contains("no option 'preme'"));
  o.codec_options = "subq=9";  // FFmpeg 5.1 would read past its table of 8 candidates
  CHECK_THROWS_WITH(mvnav::av::MvEncoder(o), Catch::Contains("subq must be 0..8, got '9'"));
  o.codec_options = "subq=x";
  CHECK_THROWS_AS(mvnav::av::MvEncoder(o), mvnav::ConfigError);
  o.codec_options = "dia_size";
  CHECK_THROWS_WITH(mvnav::av::MvEncoder(o), Catch::Contains("key=value"));
}

TEST_CASE("settings the encoder refuses and unknown containers are ConfigErrors", "[av][encoder]") {
  mvnav::av::EncoderOptions o;
  o.codec = "h263";
  o.width_px = 4000;  // within validate()'s range, beyond any H.263 picture format
  o.height_px = 3000;
  CHECK_THROWS_AS(mvnav::av::MvEncoder(o), mvnav::ConfigError);
  CHECK_THROWS_WITH(mvnav::av::MvEncoder(o), Catch::Contains("4000x3000") && Catch::Contains("Invalid argument"));
  o = {};
  o.output_path = std::string(MVNAV_TEST_TMP_DIR) + "/never.xyz";
  o.codec_options = "cmp=satd";  // the options dictionary is built before the container is checked
  CHECK_THROWS_AS(mvnav::av::MvEncoder(o), mvnav::ConfigError);
  CHECK_THROWS_WITH(mvnav::av::MvEncoder(o), Catch::Contains("cannot tell the container of"));
}

TEST_CASE("motion search: SATD differs from SAD, and codec options can turn it back exactly", "[av][encoder]") {
  mvnav::av::set_ffmpeg_log_quiet(true);
  const Pattern pattern(5);
  // Fields of a 6-frame clip of a shifting pattern (with pixel noise, so the cost choice matters).
  auto fields = [&](mvnav::av::MotionSearch search, const std::string& codec_options) {
    mvnav::av::EncoderOptions o;
    o.motion_search = search;
    o.codec_options = codec_options;
    mvnav::av::MvEncoder enc(o);
    std::mt19937 rng(9);
    std::normal_distribution<double> noise(0.0, 3.0);
    std::vector<mvnav::BlockVector> all;
    for (int i = 0; i < 6; ++i) {
      mvnav::GrayImage img = pattern.frame(o.width_px, o.height_px, 2.3 * i, -1.1 * i);
      for (auto& p : img.pixels) p = static_cast<std::uint8_t>(std::clamp(std::lround(p + noise(rng)), 0L, 255L));
      const auto& f = enc.encode(img.view());
      all.insert(all.end(), f.vectors().begin(), f.vectors().end());
    }
    return all;
  };
  const auto sad = fields(mvnav::av::MotionSearch::kSad, "");
  const auto satd = fields(mvnav::av::MotionSearch::kSatd, "");
  REQUIRE(sad.size() > 1000);
  REQUIRE(satd.size() > 1000);
  CHECK(sad != satd);
  // kSatd with its three keys set back to kSad's values encodes the same stream.
  CHECK(fields(mvnav::av::MotionSearch::kSatd, "cmp=sad:subcmp=sad:dia_size=2") == sad);
  mvnav::av::EncoderOptions bad;
  bad.motion_search = static_cast<mvnav::av::MotionSearch>(7);
  CHECK_THROWS_WITH(bad.validate(), Catch::Contains("motion_search"));
}

TEST_CASE("texture centroids: the encoder computes them from the input picture only when asked", "[av][encoder]") {
  mvnav::av::set_ffmpeg_log_quiet(true);
  const Pattern pattern(8);
  mvnav::av::EncoderOptions plain;
  mvnav::av::EncoderOptions with = plain;
  with.texture_centroids = true;
  mvnav::av::MvEncoder a(plain), b(with);
  for (int i = 0; i < 3; ++i) {
    const mvnav::GrayImage img = pattern.frame(plain.width_px, plain.height_px, 1.5 * i, 0.75 * i);
    const mvnav::MotionField fa = a.encode(img.view());
    mvnav::MotionField fb = b.encode(img.view());
    CAPTURE(i);
    CHECK_FALSE(fa.has_centroids());
    CHECK(fa.vectors().size() == fb.vectors().size());
    if (fb.empty()) continue;  // the first frame is intra
    REQUIRE(fb.has_centroids());
    // Exactly what the core function gives for the picture that was encoded.
    mvnav::MotionField again = fb;
    mvnav::compute_texture_centroids(img.view(), again);
    CHECK(std::equal(again.centroids().begin(), again.centroids().end(), fb.centroids().begin()));
    // The pattern is textured everywhere, so the offsets are small but not all zero.
    CHECK(std::any_of(fb.centroids().begin(), fb.centroids().end(), [](const auto& o) { return o.dy_px != 0.0f; }));
  }  mvnav::av::EncoderOptions bad;
  bad.texture_centroids_top_fraction = 1.0;
  CHECK_THROWS_WITH(bad.validate(), Catch::Contains("texture_centroids_top_fraction"));
}
