// LiveSource's opt-in luma copy (LiveOptions::copy_luma, for overlays): each delivered
// frame carries the picture its field came from, decoded directly or re-encoded; without
// the option it carries none.
#include "catch.hpp"

#include "mvnav/av/ffmpeg_log.hpp"
#include "mvnav/av/live_source.hpp"
#include "mvnav/av/mv_encoder.hpp"

#include <cmath>
#include <filesystem>
#include <string>

namespace {

constexpr int kFrames = 12;

/// Frame i: a texture whose mean grey level is 40 + 14 i, so a frame's luma names its index.
double frame_mean(int i) { return 40.0 + 14.0 * i; }

std::string make_levels_clip() {
  const std::string path = std::string(MVNAV_TEST_TMP_DIR) + "/live_luma_levels.mp4";
  if (std::filesystem::exists(path)) return path;
  mvnav::av::EncoderOptions eo;
  eo.width_px = 160;
  eo.height_px = 120;
  eo.frame_rate_hz = 50.0;
  eo.output_path = path + ".tmp.mp4";
  mvnav::av::MvEncoder enc(eo);
  mvnav::GrayImage img(160, 120);
  for (int i = 0; i < kFrames; ++i) {
    for (int y = 0; y < 120; ++y)
      for (int x = 0; x < 160; ++x)
        img.at(x, y) = static_cast<std::uint8_t>(frame_mean(i) + 12.0 * std::sin(x * 0.4 + i) * std::cos(y * 0.3));
    (void)enc.encode(img.view());
  }
  enc.finish();
  std::filesystem::rename(eo.output_path, path);
  return path;
}

double mean_of(const mvnav::GrayImage& g) {
  double s = 0.0;
  for (const auto p : g.pixels) s += p;
  return g.pixels.empty() ? 0.0 : s / static_cast<double>(g.pixels.size());
}

}  // namespace

TEST_CASE("LiveSource delivers each frame's luma only when asked", "[av][live]") {
  mvnav::av::set_ffmpeg_log_quiet(true);
  const std::string clip = make_levels_clip();
  for (const bool reencode : {false, true}) {
    CAPTURE(reencode);
    mvnav::av::LiveOptions o;
    o.realtime = true;  // paced: no frame is dropped before the consumer
    o.copy_luma = true;
    o.force_reencode = reencode;
    mvnav::av::LiveSource live(clip, o);
    mvnav::av::LiveFrame f;
    int n = 0;
    while (live.next(f)) {
      ++n;
      REQUIRE(f.luma.width_px == f.field.width_px());
      REQUIRE(f.luma.height_px == f.field.height_px());
      REQUIRE(f.luma.pixels.size() == 160u * 120u);
      // The decoded picture of this very frame (mpeg4 is lossy: within a few grey levels).
      CHECK(std::abs(mean_of(f.luma) - frame_mean(static_cast<int>(f.field.frame_index()))) < 4.0);
    }
    CHECK(n >= kFrames - 1);
  }
  mvnav::av::LiveOptions plain;
  plain.realtime = true;
  mvnav::av::LiveSource live(clip, plain);
  mvnav::av::LiveFrame f;
  REQUIRE(live.next(f));
  CHECK(f.luma.pixels.empty());
}
