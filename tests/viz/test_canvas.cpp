// The raster canvas: font, lines, rectangles, blending, clipping, scaling.
#include "catch.hpp"

#include "mvnav/error.hpp"
#include "mvnav/viz/canvas.hpp"

#include <set>

using namespace mvnav::viz;

namespace {
constexpr Rgb kInk{255, 0, 0};
int count_colour(const RgbImage& img, Rgb c) {
  int n = 0;
  for (int y = 0; y < img.height_px(); ++y)
    for (int x = 0; x < img.width_px(); ++x) n += img.at(x, y) == c;
  return n;
}
}  // namespace

TEST_CASE("font: one distinct glyph per printable character, only blank for space", "[viz][font]") {
  std::set<std::array<std::uint8_t, font::kGlyphHeight>> seen;
  for (int c = 32; c < 127; ++c) {
    const auto& g = font::glyph(static_cast<char>(c));
    int ink = 0;
    for (const std::uint8_t row : g) {
      CHECK(row < (1U << font::kGlyphWidth));
      ink += row != 0;
    }
    if (c == ' ') CHECK(ink == 0);
    else CHECK(ink > 0);
    seen.insert(g);
  }
  CHECK(seen.size() == 95);
  CHECK(font::glyph('\x01') == font::glyph('?'));  // not printable: '?'
}

TEST_CASE("draw_text puts exactly the glyph's bits, scaled, in each cell", "[viz][font]") {
  RgbImage img(60, 30);
  const std::string text = "A7g";
  const int scale = 2;
  const int end = draw_text(img, 3, 4, text, kInk, scale);
  CHECK(end == 3 + text_width_px(text, scale));
  CHECK(text_width_px(text, scale) == 3 * font::kAdvance * scale);
  for (int y = 0; y < img.height_px(); ++y)
    for (int x = 0; x < img.width_px(); ++x) {
      bool expect = false;
      const int cx = (x - 3) / (font::kAdvance * scale);
      const int gx = ((x - 3) % (font::kAdvance * scale)) / scale;
      const int gy = (y - 4 - scale) / scale;
      if (x >= 3 && cx < 3 && gx < font::kGlyphWidth && y >= 4 + scale && gy < font::kGlyphHeight) {
        const auto& g = font::glyph(text[static_cast<std::size_t>(cx)]);
        expect = (g[static_cast<std::size_t>(gy)] >> (font::kGlyphWidth - 1 - gx)) & 1U;
      }
      INFO("x " << x << " y " << y);
      CHECK((img.at(x, y) == kInk) == expect);
    }
}

TEST_CASE("lines: pixels along the segment, nothing else, clipped", "[viz][draw]") {
  RgbImage img(20, 12);
  draw_line(img, 2.5, 3.5, 10.5, 3.5, kInk);
  for (int y = 0; y < 12; ++y)
    for (int x = 0; x < 20; ++x) CHECK((img.at(x, y) == kInk) == (y == 3 && x >= 2 && x <= 10));

  RgbImage diag(10, 10);
  draw_line(diag, 0.5, 0.5, 9.5, 9.5, kInk);
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 10; ++x) CHECK((diag.at(x, y) == kInk) == (x == y));

  RgbImage far(10, 10);
  draw_line(far, -1e6, -5, 1e6, -5, kInk);  // wholly above: nothing, and fast
  draw_line(far, 5.5, -100.0, 5.5, 100.0, kInk);  // crosses: one full column
  CHECK(count_colour(far, kInk) == 10);
}

TEST_CASE("arrow: shaft plus head near the tip, within the arrow's box", "[viz][draw]") {
  RgbImage img(40, 40);
  draw_arrow(img, 5.5, 20.5, 30.5, 20.5, kInk, 6.0);
  int head = 0;
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 40; ++x)
      if (img.at(x, y) == kInk) {
        CHECK(x >= 5);
        CHECK(x <= 30);
        CHECK(std::abs(y - 20) <= 3);
        if (y != 20) {
          ++head;
          CHECK(x >= 24);  // head strokes only near the tip
        }
      }
  CHECK(head >= 4);
}

TEST_CASE("rectangles and blending: exact colours, clipped", "[viz][draw]") {
  RgbImage img(10, 8, Rgb{0, 0, 0});
  fill_rect(img, -3, -3, 5, 5, kInk);  // covers [0,2) x [0,2)
  CHECK(count_colour(img, kInk) == 4);
  blend_rect(img, 5, 5, 20, 20, Rgb{200, 100, 50}, 0.5);
  CHECK(img.at(9, 7) == Rgb{100, 50, 25});
  CHECK(img.at(4, 4) == Rgb{0, 0, 0});
  CHECK(mix(Rgb{0, 0, 0}, Rgb{255, 255, 255}, 0.5) == Rgb{128, 128, 128});
  RgbImage box(10, 10);
  draw_rect(box, 1, 1, 8, 8, kInk);
  CHECK(count_colour(box, kInk) == 28);  // 8x8 outline
  CHECK(box.at(4, 4) == Rgb{});
}

TEST_CASE("upscale and grey blit: every pixel becomes a factor x factor block", "[viz][draw]") {
  mvnav::GrayImage g(3, 2);
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 3; ++x) g.at(x, y) = static_cast<std::uint8_t>(10 * (y * 3 + x) + 5);
  const RgbImage rgb = gray_to_rgb(g);
  const RgbImage up = upscale(rgb, 3);
  REQUIRE(up.width_px() == 9);
  REQUIRE(up.height_px() == 6);
  RgbImage blit(9, 6);
  blit_gray_scaled(blit, g, 0, 0, 3);
  for (int y = 0; y < 6; ++y)
    for (int x = 0; x < 9; ++x) {
      const std::uint8_t v = g.at(x / 3, y / 3);
      CHECK(up.at(x, y) == Rgb{v, v, v});
      CHECK(blit.at(x, y) == Rgb{v, v, v});
    }
  RgbImage shifted(9, 6);
  blit_gray_scaled(shifted, g, -2, -1, 3);  // partly outside: clipped, no crash
  CHECK(shifted.at(0, 0) == Rgb{5, 5, 5});
  CHECK(shifted.at(1, 0) == Rgb{15, 15, 15});
  CHECK_THROWS_AS(upscale(rgb, 0), mvnav::ConfigError);
  CHECK_THROWS_AS(RgbImage(-1, 3), mvnav::ConfigError);
}
