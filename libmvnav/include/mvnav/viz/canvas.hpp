#pragma once
/// @file canvas.hpp  An 8-bit RGB raster and the drawing primitives of libmvnav's pictures:
/// lines, arrows, rectangles, alpha fills, text in an embedded 5x7 bitmap font, integer
/// upscaling. Pure C++ (no FFmpeg, no I/O); mvnav::av writes the images as PNG or video.
///
/// Pixels follow motion_field.hpp: (x, y) = (u, v), origin at the top-left corner, x right,
/// y down; pixel (i, j) covers [i, i+1) x [j, j+1), so its centre is (i + 0.5, j + 0.5).
/// Every primitive clips to the image: drawing partly or wholly outside is allowed and
/// touches only the pixels inside. Not thread-safe for one image; distinct images are
/// independent.
#include "mvnav/export.hpp"
#include "mvnav/image.hpp"

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

namespace mvnav::viz {

/// One 8-bit sRGB colour.
struct Rgb {
  std::uint8_t r = 0;
  std::uint8_t g = 0;
  std::uint8_t b = 0;
  friend bool operator==(const Rgb&, const Rgb&) = default;
};

/// `a` mixed with `b`: a * (1 - t) + b * t, t in [0, 1] (clamped), rounded.
[[nodiscard]] MVNAV_API Rgb mix(Rgb a, Rgb b, double t) noexcept;

/// An owning RGB24 image, row-major, 3 bytes per pixel (R, G, B), stride = 3 * width.
class MVNAV_API RgbImage {
 public:
  RgbImage() = default;
  /// A width x height image filled with `fill`. Throws ConfigError for a negative size.
  RgbImage(int width_px, int height_px, Rgb fill = {});

  [[nodiscard]] int width_px() const noexcept { return width_px_; }
  [[nodiscard]] int height_px() const noexcept { return height_px_; }
  [[nodiscard]] bool empty() const noexcept { return width_px_ == 0 || height_px_ == 0; }
  [[nodiscard]] bool contains(int x, int y) const noexcept {
    return x >= 0 && y >= 0 && x < width_px_ && y < height_px_;
  }
  /// Bytes per row (3 * width).
  [[nodiscard]] int stride_bytes() const noexcept { return 3 * width_px_; }
  [[nodiscard]] const std::uint8_t* data() const noexcept { return pixels_.data(); }
  [[nodiscard]] std::uint8_t* data() noexcept { return pixels_.data(); }
  [[nodiscard]] std::span<const std::uint8_t> bytes() const noexcept { return pixels_; }

  /// Colour of pixel (x, y). Precondition: contains(x, y).
  [[nodiscard]] Rgb at(int x, int y) const noexcept {
    const std::uint8_t* p = pixels_.data() + index(x, y);
    return {p[0], p[1], p[2]};
  }
  /// Sets pixel (x, y); ignored outside the image.
  void set(int x, int y, Rgb c) noexcept {
    if (!contains(x, y)) return;
    std::uint8_t* p = pixels_.data() + index(x, y);
    p[0] = c.r;
    p[1] = c.g;
    p[2] = c.b;
  }
  /// Blends `c` over pixel (x, y) with opacity alpha in [0, 1]; ignored outside the image.
  void blend(int x, int y, Rgb c, double alpha) noexcept;
  /// Fills the whole image.
  void fill(Rgb c) noexcept;
  /// Resizes (contents unspecified afterwards; storage reused when large enough).
  void resize(int width_px, int height_px);

  friend bool operator==(const RgbImage&, const RgbImage&) = default;

 private:
  [[nodiscard]] std::size_t index(int x, int y) const noexcept {
    return (static_cast<std::size_t>(y) * static_cast<std::size_t>(width_px_) + static_cast<std::size_t>(x)) * 3;
  }
  int width_px_ = 0;
  int height_px_ = 0;
  std::vector<std::uint8_t> pixels_{};
};

/// Fills the rectangle [x, x+w) x [y, y+h) (clipped).
MVNAV_API void fill_rect(RgbImage& img, int x, int y, int w, int h, Rgb c) noexcept;
/// Blends `c` over the rectangle with opacity alpha in [0, 1] (clipped).
MVNAV_API void blend_rect(RgbImage& img, int x, int y, int w, int h, Rgb c, double alpha) noexcept;
/// Outline of the rectangle [x, x+w) x [y, y+h), `thickness` px drawn inwards (clipped).
MVNAV_API void draw_rect(RgbImage& img, int x, int y, int w, int h, Rgb c, int thickness = 1) noexcept;

/// A straight line between two points in pixel coordinates (sub-pixel positions allowed;
/// the pixels whose centre lies within thickness/2 of the segment, at least the pixels a
/// 1-px DDA visits). Clipped; a segment far outside costs nothing.
MVNAV_API void draw_line(RgbImage& img, double x0, double y0, double x1, double y1, Rgb c, int thickness = 1) noexcept;

/// A line from (x0, y0) to (x1, y1) with an open arrow head at the end: two strokes of
/// length head_px at +-28 degrees from the shaft (shortened for very short arrows).
/// A zero-length arrow draws a single dot of the line's thickness.
MVNAV_API void draw_arrow(RgbImage& img, double x0, double y0, double x1, double y1, Rgb c, double head_px,
                int thickness = 1) noexcept;

/// A '+' marker of half-size `r` px centred on (x, y).
MVNAV_API void draw_cross(RgbImage& img, int x, int y, int r, Rgb c, int thickness = 1) noexcept;

/// The embedded bitmap font: printable ASCII (32..126), glyphs 5 x 7 px in a 6 x 9 cell
/// (one column and two rows of spacing). Any other character draws as '?'.
namespace font {
inline constexpr int kGlyphWidth = 5;
inline constexpr int kGlyphHeight = 7;
inline constexpr int kAdvance = 6;     ///< horizontal cell, px at scale 1
inline constexpr int kLineHeight = 9;  ///< vertical cell, px at scale 1
/// Rows of the glyph, top first; bit 4 (0x10) is the leftmost column.
[[nodiscard]] MVNAV_API const std::array<std::uint8_t, kGlyphHeight>& glyph(char c) noexcept;
}  // namespace font

/// Width of `text` drawn at `scale` (integer >= 1): size() * kAdvance * scale, px.
[[nodiscard]] MVNAV_API int text_width_px(std::string_view text, int scale = 1) noexcept;
/// Height of one text line at `scale`: kLineHeight * scale, px.
[[nodiscard]] MVNAV_API int text_height_px(int scale = 1) noexcept;
/// Draws one line of text with its cell's top-left corner at (x, y), each font pixel a
/// scale x scale square. Returns the x after the last cell. Clipped.
MVNAV_API int draw_text(RgbImage& img, int x, int y, std::string_view text, Rgb c, int scale = 1) noexcept;
/// Same, on a filled box (the text cell grown by `pad` px on every side) for legibility.
MVNAV_API int draw_text_boxed(RgbImage& img, int x, int y, std::string_view text, Rgb c, Rgb box, int scale = 1,
                    int pad = 1) noexcept;

/// A grey image as RGB (r = g = b).
[[nodiscard]] MVNAV_API RgbImage gray_to_rgb(const GrayImage& gray);
/// Writes `gray`, each pixel a factor x factor block, into `out` at (x, y) (clipped).
/// Precondition: factor >= 1.
MVNAV_API void blit_gray_scaled(RgbImage& out, const GrayImage& gray, int x, int y, int factor) noexcept;
/// Nearest-neighbour integer upscale: each pixel becomes a factor x factor block.
/// Throws ConfigError for factor < 1.
[[nodiscard]] MVNAV_API RgbImage upscale(const RgbImage& img, int factor);

}  // namespace mvnav::viz
