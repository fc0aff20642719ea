// The cliff overlay: patch shading inside the precipice layout's patches (valid vs invalid
// colour), nothing outside them, the bars' colours from the states, the state text, and
// the refusals.
#include "catch.hpp"

#include "mvnav/camera.hpp"
#include "mvnav/error.hpp"
#include "mvnav/geometry.hpp"
#include "mvnav/precipice.hpp"
#include "mvnav/viz/cliff_overlay.hpp"

#include <cstdlib>

using namespace mvnav;
using namespace mvnav::viz;

namespace {

/// Within `tol` per channel (blend_rect's alpha is fixed point).
bool near(Rgb a, Rgb b, int tol = 2) {
  return std::abs(a.r - b.r) <= tol && std::abs(a.g - b.g) <= tol && std::abs(a.b - b.b) <= tol;
}

/// A hand-built report: patch (b, p) valid when (b + p) is even; WATCHING flagged,
/// WARNING band invalid (not flagged), PANIC band valid.
PrecipiceReport hand_report() {
  PrecipiceReport r;
  r.judged = true;
  r.forward = true;
  r.watching = true;
  r.state = CliffState::kWatching;
  r.reason = DangerReason::kEdge;
  for (std::size_t b = 0; b < kPrecipiceBands; ++b)
    for (std::size_t p = 0; p < kPatchesPerBand; ++p) {
      r.bands[b].patch_valid[p] = (b + p) % 2 == 0;
      r.bands[b].patch_vectors[p] = 6;
      r.bands[b].patch_step_m[p] = 0.0123;
    }
  r.bands[0].valid = false;
  r.bands[1].valid = false;
  r.bands[2].valid = true;
  return r;
}

OverlayStyle plain_style(int scale) {
  OverlayStyle s;
  s.scale = scale;
  s.grid = false;
  s.virtual_square = false;
  return s;
}

}  // namespace

TEST_CASE("patch_rects: the precipice layout's macroblock cells in frame px", "[viz][cliff]") {
  const PrecipiceLayout pl = PrecipiceLayout::for_frame(320, 240);
  const auto rects = patch_rects(pl);
  // Fig 5.8 at 320x240: the lower 8 MB rows (rows 7..14), 3/3/2 rows, 5 patches of 4 MBs.
  CHECK(rects[0].x_px == 0);
  CHECK(rects[0].y_px == 7 * 16);
  CHECK(rects[0].w_px == 64);
  CHECK(rects[0].h_px == 48);
  CHECK(rects[4].x_px == 256);
  CHECK(rects[5].y_px == 10 * 16);
  CHECK(rects[10].y_px == 13 * 16);
  CHECK(rects[10].h_px == 32);
  CHECK(rects[14].x_px + rects[14].w_px == 320);
  CHECK(rects[14].y_px + rects[14].h_px == 240);
}

TEST_CASE("cliff overlay of a hand-built report: patch shading, bars, nothing elsewhere", "[viz][cliff]") {
  const LookupTable lut{CameraSetup{}};
  const PrecipiceLayout pl = PrecipiceLayout::for_frame(320, 240);
  for (const int scale : {1, 2}) {
    CAPTURE(scale);
    const CliffOverlay overlay(lut.geometry(), pl, plain_style(scale));
    const OverlayLayout& l = overlay.layout();
    REQUIRE(l.scale == scale);
    REQUIRE(l.bars_height_px > 0);
    REQUIRE(l.extra_lines >= 4);
    const PrecipiceReport r = hand_report();
    RgbImage img;
    // No picture: the frame area is the flat margin colour, so the shading is exact.
    overlay.render(GrayImage{}, MotionField(320, 240), nullptr, {}, r, img);
    REQUIRE(img.width_px() == l.width_px);
    REQUIRE(img.height_px() == l.height_px);
    const Rgb bg = overlay.style().palette.margin;
    const CliffPalette& pal = overlay.palette();
    const Rgb want_valid = mix(bg, pal.valid, pal.patch_alpha);
    const Rgb want_invalid = mix(bg, pal.invalid, pal.patch_alpha);
    const auto rects = patch_rects(pl);
    for (std::size_t i = 0; i < rects.size(); ++i) {
      CAPTURE(i);
      const PatchRect& p = rects[i];
      const bool valid = r.bands[i / 5].patch_valid[i % 5];
      // Sample the lower right quarter: clear of the outline and the value text.
      for (const double fx : {0.6, 0.8})
        for (const double fy : {0.7, 0.85}) {
          const int x = static_cast<int>(l.canvas_x(p.x_px + fx * p.w_px));
          const int y = static_cast<int>(l.canvas_y(p.y_px + fy * p.h_px));
          const Rgb c = img.at(x, y);
          CHECK(near(c, valid ? want_valid : want_invalid));
          CHECK_FALSE(near(c, valid ? want_invalid : want_valid, 20));
        }
    }
    // Above the patches (frame rows 0..111) nothing is drawn: the margin colour, exactly.
    for (const int v : {5, 50, 100})
      for (const int u : {5, 160, 315}) CHECK(img.at(static_cast<int>(l.canvas_x(u)), static_cast<int>(l.canvas_y(v))) == bg);
    // Bars: WATCHING flagged (red), WARNING invalid (amber), PANIC valid (grey); sampled
    // near the bottom of each bar, below the label.
    const int by = l.bars_y_px + l.bars_height_px - 2 * l.text_scale - 1;
    CHECK(img.at(l.width_px / 6, by) == pal.invalid);
    CHECK(img.at(l.width_px / 2, by) == pal.amber);
    CHECK(img.at(5 * l.width_px / 6, by) == pal.grey);
    // Patch values: a text box (dark) at each patch's top-left corner, glyphs in the patch's colour.
    REQUIRE(overlay.patch_values_drawn());
    const PatchRect& p0 = rects[0];  // valid
    const int x0 = static_cast<int>(l.canvas_x(p0.x_px)), y0 = static_cast<int>(l.canvas_y(p0.y_px));
    int dark = 0, glyph = 0;
    for (int y = y0; y < y0 + 3 * text_height_px(overlay.value_text_scale()); ++y)
      for (int x = x0; x < x0 + text_width_px("12.3", overlay.value_text_scale()) + 12; ++x) {
        dark += img.at(x, y) == Rgb{16, 16, 16} ? 1 : 0;
        glyph += img.at(x, y) == pal.valid ? 1 : 0;
      }
    CHECK(dark > 20);
    CHECK(glyph > 10);
  }
}

TEST_CASE("cliff overlay: every bar red on a fail-safe PANIC, a palette is honoured", "[viz][cliff]") {
  const LookupTable lut{CameraSetup{}};
  const PrecipiceLayout pl = PrecipiceLayout::for_frame(320, 240);
  CliffPalette pal;
  pal.patch_alpha = 1.0;  // opaque: the patch colour itself
  pal.valid = Rgb{0, 0, 255};
  pal.invalid = Rgb{255, 0, 255};
  const CliffOverlay overlay(lut.geometry(), pl, plain_style(2), 0.5, pal);
  PrecipiceReport r;  // bands default: every patch invalid, every band valid
  r.forward = true;
  r.watching = r.warning = r.panic = true;
  r.state = CliffState::kPanic;
  r.reason = DangerReason::kTooFewVectors;
  CHECK(state_text(r) == "PANIC - too few vectors");
  const auto bs = band_states(r);
  CHECK((bs[0] == BandState::kFlagged && bs[1] == BandState::kFlagged && bs[2] == BandState::kFlagged));
  RgbImage img;
  overlay.render(GrayImage{}, MotionField(320, 240), nullptr, {}, r, img);
  const OverlayLayout& l = overlay.layout();
  const int by = l.bars_y_px + l.bars_height_px - 2 * l.text_scale - 1;
  for (const int x : {l.width_px / 6, l.width_px / 2, 5 * l.width_px / 6}) CHECK(img.at(x, by) == pal.invalid);
  const PatchRect p = patch_rects(pl)[12];
  CHECK(img.at(static_cast<int>(l.canvas_x(p.x_px + 0.7 * p.w_px)), static_cast<int>(l.canvas_y(p.y_px + 0.8 * p.h_px))) ==
        pal.invalid);
}

TEST_CASE("cliff overlay: band states and texts from a report", "[viz][cliff]") {
  PrecipiceReport r;
  CHECK(state_text(r) == "CLEAR");
  auto bs = band_states(r);
  CHECK((bs[0] == BandState::kValid && bs[1] == BandState::kValid && bs[2] == BandState::kValid));
  r.bands[1].valid = false;
  r.state = CliffState::kWarning;
  r.warning = true;
  r.reason = DangerReason::kEdge;
  CHECK(state_text(r) == "WARNING - edge");
  bs = band_states(r);
  CHECK(bs[0] == BandState::kValid);
  CHECK(bs[1] == BandState::kFlagged);
  r.warning = false;
  CHECK(band_states(r)[1] == BandState::kInvalid);
  r.bands[2].patch_valid = {true, false, true, false, false};
  const auto v = patch_validity(r);
  CHECK(v[10] == 1);
  CHECK(v[11] == 0);
  CHECK(v[12] == 1);
  CHECK(v[0] == 0);
}

TEST_CASE("cliff overlay refuses a layout of another frame size and a bad alpha", "[viz][cliff]") {
  const LookupTable lut{CameraSetup{}};
  CHECK_THROWS_AS(CliffOverlay(lut.geometry(), PrecipiceLayout::for_frame(640, 480)), ConfigError);
  CliffPalette bad;
  bad.patch_alpha = 1.5;
  CHECK_THROWS_AS(CliffOverlay(lut.geometry(), PrecipiceLayout::for_frame(320, 240), {}, 0.5, bad), ConfigError);
  OverlayStyle s;
  s.extra_panel_lines = 99;
  CHECK_THROWS_AS(CliffOverlay(lut.geometry(), PrecipiceLayout::for_frame(320, 240), s), ConfigError);
}
