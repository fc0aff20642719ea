// The odometry overlay: arrows exactly where the vectors are, coloured by their records;
// the picture underneath; the layout; the cliff hook.
#include "catch.hpp"
#include "synthetic_field.hpp"

#include "mvnav/camera.hpp"
#include "mvnav/error.hpp"
#include "mvnav/geometry.hpp"
#include "mvnav/planar.hpp"
#include "mvnav/viz/overlay.hpp"
#include "mvnav/vodometry.hpp"

#include <algorithm>
#include <cmath>
#include <map>

using namespace mvnav;
using namespace mvnav::viz;

namespace {

bool same(Rgb a, Rgb b) { return a == b; }

/// Every colour an arrow can have, with the palette's defaults.
std::vector<Rgb> arrow_colours(const OverlayPalette& p) {
  std::vector<Rgb> c = {p.forward, p.backward, p.left, p.right, p.gated, p.unused, p.zero};
  for (const Rgb v : {p.forward, p.backward, p.left, p.right}) c.push_back(mix(v, p.panel, p.loser_dim));
  return c;
}

bool is_arrow_colour(Rgb c, const std::vector<Rgb>& set) {
  return std::any_of(set.begin(), set.end(), [&](Rgb a) { return same(a, c); });
}

/// Canvas box an arrow of vector v can cover (its segment grown by the head and thickness).
struct Box {
  double x0, y0, x1, y1;
  bool contains(int x, int y) const { return x >= x0 && x <= x1 && y >= y0 && y <= y1; }
};
Box arrow_box(const BlockVector& v, const OverlayLayout& l, double gain) {
  const double ax = l.canvas_x(v.dst_x), ay = l.canvas_y(v.dst_y);
  const Eigen::Vector2d m = v.motion_px() * gain;
  const double bx = ax + m.x() * l.scale, by = ay + m.y() * l.scale;
  const double g = 3.0 * l.scale + 2.0 * l.scale;  // head length plus thickness margin
  return {std::min(ax, bx) - g, std::min(ay, by) - g, std::max(ax, bx) + g, std::max(ay, by) + g};
}

}  // namespace

TEST_CASE("overlay layout: upscaled frame, even canvas, margin for the vanishing point", "[viz][overlay]") {
  const CameraGeometry g = derive_geometry(CameraSetup{});
  const OverlayLayout l = overlay_layout(g);
  CHECK(l.scale == 2);  // 320 px wide: x2 to about 640
  CHECK(l.width_px == 640);
  CHECK(l.width_px % 2 == 0);
  CHECK(l.height_px % 2 == 0);
  // The vanishing point (v = H/2 - v_y, above the frame) lies inside the canvas.
  CHECK(l.canvas_y(g.horizon_v_px) >= 0.0);
  CHECK(l.canvas_y(g.horizon_v_px) < l.frame_y_px);
  CHECK(l.panel_y_px == l.frame_y_px + 240 * 2);
  CHECK(l.height_px > l.panel_y_px);
  CameraSetup small;
  small.width_px = 160;
  small.height_px = 120;
  CHECK(overlay_layout(derive_geometry(small)).scale == 4);
  OverlayStyle bad;
  bad.arrow_gain = 0;
  CHECK_THROWS_AS(overlay_layout(g, bad), ConfigError);
}

TEST_CASE("overlay of a synthetic field: arrow pixels at the vectors and nowhere else", "[viz][overlay]") {
  const CameraSetup setup;
  const CameraModel cam(setup);
  const LookupTable lut(setup);
  // Forward 2 cm with a few outliers: kept FORWARD voters, gated ones, and losers.
  MotionField field = testing::exact_field(cam, 0.02, 0.0, 0.0);
  auto& vs = field.mutable_vectors();
  REQUIRE(vs.size() > 100);
  std::size_t n_modified = 0;
  for (std::size_t i = 0; i < vs.size(); i += 17, ++n_modified) {
    if (vs[i].dst_y < 120) continue;
    vs[i].motion_x = (i % 2 ? 1 : -1) * 40;  // sideways: votes LEFT/RIGHT or is gated
  }
  StepDebug debug;
  const OdometryStep step = estimate_step(field, lut, VOdometryParams{}, &debug);
  REQUIRE(step.motion == MotionClass::kForward);
  const Classification& cls = debug.classification;

  OverlayStyle style;
  style.grid = false;
  const OdometryOverlay overlay(lut.geometry(), style);
  const OverlayLayout& l = overlay.layout();
  const RgbImage img = overlay.render(GrayImage{}, field, &cls, {});
  REQUIRE(img.width_px() == l.width_px);
  REQUIRE(img.height_px() == l.height_px);

  const auto colours = arrow_colours(style.palette);
  std::vector<Box> boxes;
  for (const BlockVector& v : field.vectors()) boxes.push_back(arrow_box(v, l, style.arrow_gain));
  int arrow_pixels = 0;
  for (int y = 0; y < l.panel_y_px; ++y)
    for (int x = 0; x < l.width_px; ++x) {
      if (!is_arrow_colour(img.at(x, y), colours)) continue;
      ++arrow_pixels;
      const bool near_vector = std::any_of(boxes.begin(), boxes.end(), [&](const Box& b) { return b.contains(x, y); });
      INFO("arrow-coloured pixel at " << x << "," << y);
      CHECK(near_vector);
    }
  CHECK(arrow_pixels > 0);
  // Each vector's base pixel carries the colour its record asks for (topmost arrow wins
  // where arrows overlap, so check the kept ones, drawn last, and the unused ones above
  // the evaluated area, where nothing else is drawn).
  int checked_kept = 0, checked_unused = 0;
  for (std::size_t i = 0; i < vs.size(); ++i) {
    const BlockVector& v = vs[i];
    const auto& rec = cls.vectors[i];
    const ArrowKind kind = arrow_kind(v, &rec, cls.winner);
    const Rgb want = arrow_colour(kind, rec.vote, style.palette);
    const int x = static_cast<int>(l.canvas_x(v.dst_x)), y = static_cast<int>(l.canvas_y(v.dst_y));
    if (kind == ArrowKind::kKept) {
      CHECK(same(img.at(x, y), want));
      CHECK(same(want, style.palette.forward));
      ++checked_kept;
    } else if (kind == ArrowKind::kUnused && v.dst_y < 100) {
      CHECK(same(img.at(x, y), style.palette.unused));
      ++checked_unused;
    }
  }
  CHECK(checked_kept >= 35);
  CHECK(checked_unused > 0);
  CHECK(std::count_if(cls.vectors.begin(), cls.vectors.end(),
                      [&](const VectorVote& r) { return r.use == VectorUse::kVoted && !r.kept; }) > 0);

  // The same overlay without vectors has no arrow pixel at all.
  MotionField empty(setup.width_px, setup.height_px);
  const RgbImage none = overlay.render(GrayImage{}, empty, nullptr, {});
  int stray = 0;
  for (int y = 0; y < l.panel_y_px; ++y)
    for (int x = 0; x < l.width_px; ++x) stray += is_arrow_colour(none.at(x, y), colours);
  CHECK(stray == 0);
}

TEST_CASE("planar overlay: inliers in the dominant motion's colour, the injected outliers in the gated colour",
          "[viz][overlay][planar]") {
  const CameraSetup setup;
  const CameraModel cam(setup);
  const LookupTable lut(setup);
  // A 2 cm forward step (arc left) with every 9th vector of the evaluated area thrown sideways.
  MotionField field = testing::exact_field(cam, 0.02, 0.0002, 0.02);
  auto& vs = field.mutable_vectors();
  std::vector<bool> thrown(vs.size(), false);
  for (std::size_t i = 0; i < vs.size(); i += 9) {
    if (vs[i].dst_y < 120) continue;
    vs[i].motion_x += (i % 2 ? 1 : -1) * 40;
    thrown[i] = true;
  }
  PlanarEstimator est;
  std::vector<PlanarVectorUse> uses;
  const PlanarStep st = est.estimate(field, lut, uses);
  REQUIRE(st.status == PlanarStatus::kOk);
  REQUIRE(st.dominant == MotionClass::kForward);

  OverlayStyle style;
  style.grid = false;
  style.virtual_square = false;
  const OdometryOverlay overlay(lut.geometry(), style, PlanarParams{}.eval_top_fraction);
  const OverlayLayout& l = overlay.layout();
  RgbImage img;
  overlay.render_planar(GrayImage{}, field, uses, st.dominant, {}, img);
  // Each vector's base pixel: inliers (drawn last) FORWARD green; the thrown ones, where no
  // inlier covers them, the gated colour; those above the area unused.
  int inliers = 0, outliers = 0, unused = 0;
  for (std::size_t i = 0; i < vs.size(); ++i) {
    const int x = static_cast<int>(l.canvas_x(vs[i].dst_x)), y = static_cast<int>(l.canvas_y(vs[i].dst_y));
    if (uses[i] == PlanarVectorUse::kInlier) {
      CHECK(!thrown[i]);
      CHECK(same(img.at(x, y), style.palette.forward));
      ++inliers;
    } else if (thrown[i]) {
      CHECK(uses[i] != PlanarVectorUse::kInlier);
      if (uses[i] == PlanarVectorUse::kOutlier && same(img.at(x, y), style.palette.gated)) ++outliers;
    } else if (vs[i].dst_y < 90) {
      CHECK(uses[i] == PlanarVectorUse::kUnused);
      CHECK(same(img.at(x, y), style.palette.unused));
      ++unused;
    }
  }
  CHECK(inliers == st.inliers);
  CHECK(inliers >= 100);
  CHECK(outliers >= 5);
  CHECK(unused > 0);
  // Without uses (a size mismatch) every vector is drawn unused: no FORWARD pixel.
  overlay.render_planar(GrayImage{}, field, {}, st.dominant, {}, img);
  int green = 0;
  for (int y = 0; y < l.panel_y_px; ++y)
    for (int x = 0; x < l.width_px; ++x) green += same(img.at(x, y), style.palette.forward) ? 1 : 0;
  CHECK(green == 0);
}

TEST_CASE("overlay: the frame shows through, scaled, away from the drawing", "[viz][overlay]") {
  const CameraSetup setup;
  const LookupTable lut(setup);
  GrayImage luma(setup.width_px, setup.height_px);
  for (int y = 0; y < luma.height_px; ++y)
    for (int x = 0; x < luma.width_px; ++x) luma.at(x, y) = static_cast<std::uint8_t>((x * 7 + y * 3) % 200 + 20);
  OverlayStyle style;
  style.grid = false;
  style.virtual_square = false;
  const OdometryOverlay overlay(lut.geometry(), style);
  const OverlayLayout& l = overlay.layout();
  CHECK(l.frame_y_px == 0);  // no square: no margin
  const RgbImage img = overlay.render(luma, MotionField(setup.width_px, setup.height_px), nullptr, {});
  for (const auto& [u, v] : {std::pair{0, 0}, std::pair{100, 50}, std::pair{319, 239}})
    for (int dy = 0; dy < l.scale; ++dy)
      for (int dx = 0; dx < l.scale; ++dx) {
        const std::uint8_t g = luma.at(u, v);
        CHECK(img.at(l.frame_x_px + u * l.scale + dx, l.frame_y_px + v * l.scale + dy) == Rgb{g, g, g});
      }
  GrayImage wrong(10, 10);
  CHECK_THROWS_AS(overlay.render(wrong, MotionField(setup.width_px, setup.height_px), nullptr, {}), ConfigError);
}

TEST_CASE("cliff overlay hook: patches shaded by validity, three status bars", "[viz][overlay]") {
  const LookupTable lut{CameraSetup{}};
  OverlayStyle style;
  style.status_bars = true;
  style.grid = false;
  style.virtual_square = false;
  const OdometryOverlay overlay(lut.geometry(), style);
  const OverlayLayout& l = overlay.layout();
  REQUIRE(l.bars_height_px > 0);
  GrayImage grey(320, 240, 100);
  RgbImage img = overlay.render(grey, MotionField(320, 240), nullptr, {});
  const std::vector<PatchRect> patches = {{0, 112, 64, 48}, {64, 112, 64, 48}};
  const std::vector<std::uint8_t> valid = {1, 0};
  draw_cliff_overlay(img, l, patches, valid, {BandState::kValid, BandState::kInvalid, BandState::kFlagged});
  // Inside the patches (away from the outline): grey 100 blended 30 % toward green / red.
  const Rgb in_valid = img.at(static_cast<int>(l.canvas_x(32)), static_cast<int>(l.canvas_y(136)));
  const Rgb in_invalid = img.at(static_cast<int>(l.canvas_x(96)), static_cast<int>(l.canvas_y(136)));
  CHECK(in_valid.g > in_valid.r);
  CHECK(in_invalid.r > in_invalid.g);
  CHECK(img.at(static_cast<int>(l.canvas_x(200)), static_cast<int>(l.canvas_y(136))) == Rgb{100, 100, 100});
  // Bars: left grey (valid), middle amber (invalid), right red (flagged); sample near their bottom edge.
  const int by = l.bars_y_px + l.bars_height_px - 2 * l.text_scale - 1;  // below the label
  const Rgb b0 = img.at(l.width_px / 6, by), b1 = img.at(l.width_px / 2, by), b2 = img.at(5 * l.width_px / 6, by);
  CHECK((b0.r == b0.g && b0.g == b0.b));
  CHECK((b1.r > 200 && b1.g > 100 && b1.b < 50));
  CHECK((b2.r > 200 && b2.g < 100));
}
