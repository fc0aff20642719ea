// The encoder's search range: EncoderOptions::me_range_px is in pixels for every codec, and
// LiveSource's raw-frame path doubles it when the motion approaches it.
#include "catch.hpp"

#include "mvnav/av/ffmpeg_log.hpp"
#include "mvnav/av/live_source.hpp"
#include "mvnav/av/mv_encoder.hpp"
#include "mvnav/image.hpp"
#include "mvnav/motion_field.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

namespace {

using mvnav::av::LiveFrame;
using mvnav::av::LiveOptions;
using mvnav::av::LiveSource;

std::string tmp(const std::string& name) { return std::string(MVNAV_TEST_TMP_DIR) + "/range_" + name; }

/// Frame i of a random texture (value noise: random grey levels on a 4 px lattice,
/// bilinearly interpolated; not periodic, so a 10 px shift has one match) whose content
/// moves `dx` px right per frame.
mvnav::GrayImage pattern_frame(int w, int h, int i, int dx, int frames) {
  constexpr int kCell = 4;
  const int canvas_w = w + frames * dx + 2 * kCell;
  const int lw = canvas_w / kCell + 2;
  const int lh = h / kCell + 2;
  std::vector<double> lattice(static_cast<std::size_t>(lw) * static_cast<std::size_t>(lh));
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> grey(30.0, 225.0);
  for (double& g : lattice) g = grey(rng);
  auto at = [&](int lx, int ly) { return lattice[static_cast<std::size_t>(ly * lw + lx)]; };
  mvnav::GrayImage img(w, h);
  const int off = frames * dx - i * dx;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int cx = x + off;
      const int lx = cx / kCell;
      const int ly = y / kCell;
      const double fx = static_cast<double>(cx % kCell) / kCell;
      const double fy = static_cast<double>(y % kCell) / kCell;
      const double v = (1 - fy) * ((1 - fx) * at(lx, ly) + fx * at(lx + 1, ly)) +
                       fy * ((1 - fx) * at(lx, ly + 1) + fx * at(lx + 1, ly + 1));
      img.at(x, y) = static_cast<std::uint8_t>(std::lround(v));
    }
  return img;
}

std::string make_clip(const std::string& name, int w, int h, int frames, double fps, int dx) {
  const std::string path = tmp(name);
  if (std::filesystem::exists(path)) return path;
  mvnav::av::EncoderOptions eo;
  eo.width_px = w;
  eo.height_px = h;
  eo.frame_rate_hz = fps;
  eo.output_path = path;
  mvnav::av::MvEncoder enc(eo);
  for (int i = 0; i < frames; ++i) (void)enc.encode(pattern_frame(w, h, i, dx, frames).view());
  enc.finish();
  return path;
}

/// Median and largest |motion_x| of a field's past-reference vectors, px.
struct DxStats {
  double median = std::nan("");
  double max_abs = 0.0;
  std::size_t n = 0;
};
DxStats dx_stats(const mvnav::MotionField& f) {
  std::vector<double> v;
  DxStats s;
  for (const auto& b : f.vectors())
    if (b.source < 0) {
      v.push_back(static_cast<double>(b.motion_x) / b.motion_scale);
      s.max_abs = std::max(s.max_abs, std::abs(v.back()));
    }
  s.n = v.size();
  if (v.empty()) return s;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  s.median = v[v.size() / 2];
  return s;
}

}  // namespace

TEST_CASE("EncoderOptions::me_range_px limits the vectors in pixels", "[av][encoder][range]") {
  mvnav::av::set_ffmpeg_log_quiet(true);
  // Content moves 10 px per frame. FFmpeg's me_range is in the codec's sub-pel units
  // (quarter-pel for mpeg4 qpel, half-pel for mpeg2video); the option is in pixels.
  for (const char* codec : {"mpeg4", "mpeg2video"}) {
    for (const int range : {0, 6, 16}) {
      CAPTURE(codec, range);
      mvnav::av::EncoderOptions eo;
      eo.codec = codec;
      eo.width_px = 160;
      eo.height_px = 128;
      eo.me_range_px = range;
      mvnav::av::MvEncoder enc(eo);
      const int frames = 6;
      for (int i = 0; i < frames; ++i) {
        const mvnav::MotionField& f = enc.encode(pattern_frame(160, 128, i, 10, frames).view());
        if (i == 0) continue;
        const DxStats s = dx_stats(f);
        if (range == 6) {
          CHECK(s.max_abs <= 6.0);  // nothing beyond the range (those blocks are intra)
        } else {
          REQUIRE(s.n > 0);
          CHECK(s.median == Approx(-10.0).margin(0.25));  // the motion is found
        }
      }
    }
  }
}

TEST_CASE("LiveSource doubles a too small search range on the raw-frame path", "[av][live][range]") {
  mvnav::av::set_ffmpeg_log_quiet(true);
  const int frames = 30;
  const std::string clip = make_clip("shift10.mp4", 160, 128, frames, 50.0, 10);
  LiveOptions o;
  o.realtime = true;  // paced: a fast consumer loses nothing
  o.queue_frames = 2;
  o.force_reencode = true;
  o.encoder.me_range_px = 4;

  SECTION("raised: 4 -> 8 -> 16 -> 32 px, then the 10 px motion is measured") {
    LiveSource live(clip, o);
    REQUIRE(live.reencodes());
    CHECK(live.stats().me_range_px == 4);
    LiveFrame f;
    int measured = 0;
    std::int64_t delivered = 0;
    while (live.next(f)) {
      ++delivered;
      if (f.field.frame_index() < 6 || f.field.type() != mvnav::PictureType::kP) continue;
      ++measured;
      CHECK(dx_stats(f.field).median == Approx(-10.0).margin(0.25));
    }
    CHECK(delivered == frames);
    // Frame 0 is the only I-frame: a re-opened encoder is primed with the previous picture, so
    // frames 2, 4 and 6 (the re-opens) are P-frames that measure their step; 6..29 are counted.
    CHECK(measured == frames - 6);
    const auto st = live.stats();
    CHECK(st.search_range_raises == 3);
    CHECK(st.me_range_px == 32);
  }
  SECTION("not raised when asked not to, or when recording a file") {
    for (const bool recording : {false, true}) {
      CAPTURE(recording);
      LiveOptions p = o;
      if (recording) {
        p.encoder.output_path = tmp("recorded.mkv");
      } else {
        p.raise_search_range = false;
      }
      LiveSource live(clip, p);
      LiveFrame f;
      while (live.next(f)) {
        if (f.field.frame_index() == 0) continue;
        CHECK(dx_stats(f.field).max_abs <= 4.0);  // the motion stays out of reach
      }
      live.finish();
      CHECK(live.stats().search_range_raises == 0);
      CHECK(live.stats().me_range_px == 4);
    }
  }
}
