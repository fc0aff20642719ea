#include "mvnav/viz/canvas.hpp"

#include "mvnav/error.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

namespace mvnav::viz {

namespace {

std::uint8_t mix_channel(std::uint8_t a, std::uint8_t b, double t) noexcept {
  const double v = static_cast<double>(a) + (static_cast<double>(b) - static_cast<double>(a)) * t;
  return static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
}

/// Clips [x, x+w) x [y, y+h) to the image; false when nothing is left.
bool clip_rect(const RgbImage& img, int& x, int& y, int& w, int& h) noexcept {
  int x1 = x + w, y1 = y + h;
  x = std::max(x, 0);
  y = std::max(y, 0);
  x1 = std::min(x1, img.width_px());
  y1 = std::min(y1, img.height_px());
  w = x1 - x;
  h = y1 - y;
  return w > 0 && h > 0;
}

/// Liang-Barsky clip of a segment to [lo_x, hi_x] x [lo_y, hi_y]; false when outside.
bool clip_segment(double& x0, double& y0, double& x1, double& y1, double lo_x, double lo_y, double hi_x,
                  double hi_y) noexcept {
  double t0 = 0.0, t1 = 1.0;
  const double dx = x1 - x0, dy = y1 - y0;
  const double p[4] = {-dx, dx, -dy, dy};
  const double q[4] = {x0 - lo_x, hi_x - x0, y0 - lo_y, hi_y - y0};
  for (int i = 0; i < 4; ++i) {
    if (p[i] == 0.0) {
      if (q[i] < 0.0) return false;
      continue;
    }
    const double r = q[i] / p[i];
    if (p[i] < 0.0) {
      if (r > t1) return false;
      t0 = std::max(t0, r);
    } else {
      if (r < t0) return false;
      t1 = std::min(t1, r);
    }
  }
  const double ax = x0 + t0 * dx, ay = y0 + t0 * dy;
  x1 = x0 + t1 * dx;
  y1 = y0 + t1 * dy;
  x0 = ax;
  y0 = ay;
  return true;
}

/// A thickness x thickness square of pixels around the pixel containing (x, y).
void stamp(RgbImage& img, double x, double y, Rgb c, int thickness) noexcept {
  const int cx = static_cast<int>(std::floor(x));
  const int cy = static_cast<int>(std::floor(y));
  if (thickness <= 1) {
    img.set(cx, cy, c);
    return;
  }
  const int lo = -(thickness - 1) / 2;
  fill_rect(img, cx + lo, cy + lo, thickness, thickness, c);
}

}  // namespace

Rgb mix(Rgb a, Rgb b, double t) noexcept {
  t = std::clamp(t, 0.0, 1.0);
  return {mix_channel(a.r, b.r, t), mix_channel(a.g, b.g, t), mix_channel(a.b, b.b, t)};
}

RgbImage::RgbImage(int width_px, int height_px, Rgb fill_colour) {
  resize(width_px, height_px);
  fill(fill_colour);
}

void RgbImage::resize(int width_px, int height_px) {
  if (width_px < 0 || height_px < 0)
    throw ConfigError("RgbImage: width and height must be >= 0, got " + std::to_string(width_px) + "x" +
                      std::to_string(height_px));
  width_px_ = width_px;
  height_px_ = height_px;
  pixels_.resize(static_cast<std::size_t>(width_px) * static_cast<std::size_t>(height_px) * 3);
}

void RgbImage::blend(int x, int y, Rgb c, double alpha) noexcept {
  if (!contains(x, y)) return;
  std::uint8_t* p = pixels_.data() + index(x, y);
  alpha = std::clamp(alpha, 0.0, 1.0);
  p[0] = mix_channel(p[0], c.r, alpha);
  p[1] = mix_channel(p[1], c.g, alpha);
  p[2] = mix_channel(p[2], c.b, alpha);
}

namespace {
/// Blends c over n consecutive pixels at p with opacity a/256 (integer, rounded).
void blend_run(std::uint8_t* p, int n, Rgb c, unsigned a) noexcept {
  const unsigned na = 256 - a;
  const unsigned cr = c.r * a + 128, cg = c.g * a + 128, cb = c.b * a + 128;
  for (int i = 0; i < n; ++i, p += 3) {
    p[0] = static_cast<std::uint8_t>((p[0] * na + cr) >> 8);
    p[1] = static_cast<std::uint8_t>((p[1] * na + cg) >> 8);
    p[2] = static_cast<std::uint8_t>((p[2] * na + cb) >> 8);
  }
}
}  // namespace

void RgbImage::fill(Rgb c) noexcept {
  for (std::size_t i = 0; i + 2 < pixels_.size(); i += 3) {
    pixels_[i] = c.r;
    pixels_[i + 1] = c.g;
    pixels_[i + 2] = c.b;
  }
}

void fill_rect(RgbImage& img, int x, int y, int w, int h, Rgb c) noexcept {
  if (!clip_rect(img, x, y, w, h)) return;
  for (int j = y; j < y + h; ++j) {
    std::uint8_t* p = img.data() + (static_cast<std::size_t>(j) * static_cast<std::size_t>(img.width_px()) +
                                    static_cast<std::size_t>(x)) * 3;
    for (int i = 0; i < w; ++i, p += 3) {
      p[0] = c.r;
      p[1] = c.g;
      p[2] = c.b;
    }
  }
}

void blend_rect(RgbImage& img, int x, int y, int w, int h, Rgb c, double alpha) noexcept {
  if (!clip_rect(img, x, y, w, h)) return;
  const auto a = static_cast<unsigned>(std::lround(std::clamp(alpha, 0.0, 1.0) * 256.0));
  for (int j = y; j < y + h; ++j)
    blend_run(img.data() + (static_cast<std::size_t>(j) * static_cast<std::size_t>(img.width_px()) +
                            static_cast<std::size_t>(x)) * 3,
              w, c, a);
}

void draw_rect(RgbImage& img, int x, int y, int w, int h, Rgb c, int thickness) noexcept {
  if (w <= 0 || h <= 0) return;
  const int t = std::clamp(thickness, 1, std::max(1, std::min(w, h)));
  fill_rect(img, x, y, w, t, c);
  fill_rect(img, x, y + h - t, w, t, c);
  fill_rect(img, x, y, t, h, c);
  fill_rect(img, x + w - t, y, t, h, c);
}

void draw_line(RgbImage& img, double x0, double y0, double x1, double y1, Rgb c, int thickness) noexcept {
  if (!std::isfinite(x0) || !std::isfinite(y0) || !std::isfinite(x1) || !std::isfinite(y1)) return;
  const double m = thickness;
  if (!clip_segment(x0, y0, x1, y1, -m, -m, img.width_px() + m, img.height_px() + m)) return;
  // DDA through pixel centres: a step of at most one pixel along the major axis.
  const double dx = x1 - x0, dy = y1 - y0;
  const int steps = static_cast<int>(std::ceil(std::max(std::abs(dx), std::abs(dy))));
  if (steps == 0) {
    stamp(img, x0, y0, c, thickness);
    return;
  }
  for (int k = 0; k <= steps; ++k) {
    const double t = static_cast<double>(k) / steps;
    stamp(img, x0 + t * dx, y0 + t * dy, c, thickness);
  }
}

void draw_arrow(RgbImage& img, double x0, double y0, double x1, double y1, Rgb c, double head_px,
                int thickness) noexcept {
  const double dx = x1 - x0, dy = y1 - y0;
  const double len = std::hypot(dx, dy);
  draw_line(img, x0, y0, x1, y1, c, thickness);
  if (!(len > 0.0)) return;
  const double head = std::min(head_px, 0.6 * len);
  if (head < 1.0) return;
  const double ux = -dx / len, uy = -dy / len;  // from the tip back along the shaft
  constexpr double kCos = 0.88294759285892694;  // cos(28 deg)
  constexpr double kSin = 0.46947156278589081;  // sin(28 deg)
  for (const double s : {kSin, -kSin}) {
    const double hx = ux * kCos - uy * s, hy = ux * s + uy * kCos;
    draw_line(img, x1, y1, x1 + head * hx, y1 + head * hy, c, thickness);
  }
}

void draw_cross(RgbImage& img, int x, int y, int r, Rgb c, int thickness) noexcept {
  const double cx = x + 0.5, cy = y + 0.5;
  draw_line(img, cx - r, cy, cx + r, cy, c, thickness);
  draw_line(img, cx, cy - r, cx, cy + r, c, thickness);
}

int text_width_px(std::string_view text, int scale) noexcept {
  return static_cast<int>(text.size()) * font::kAdvance * std::max(1, scale);
}

int text_height_px(int scale) noexcept { return font::kLineHeight * std::max(1, scale); }

int draw_text(RgbImage& img, int x, int y, std::string_view text, Rgb c, int scale) noexcept {
  scale = std::max(1, scale);
  // One row of spacing above the glyph (the cell is 9 rows: 1 above, 7 glyph, 1 below).
  const int top = y + scale;
  for (const char ch : text) {
    const auto& rows = font::glyph(ch);
    for (int r = 0; r < font::kGlyphHeight; ++r) {
      const unsigned bits = rows[static_cast<std::size_t>(r)];
      if (bits == 0) continue;
      for (int col = 0; col < font::kGlyphWidth; ++col)
        if (bits & (1U << (font::kGlyphWidth - 1 - col)))
          fill_rect(img, x + col * scale, top + r * scale, scale, scale, c);
    }
    x += font::kAdvance * scale;
  }
  return x;
}

int draw_text_boxed(RgbImage& img, int x, int y, std::string_view text, Rgb c, Rgb box, int scale, int pad) noexcept {
  fill_rect(img, x - pad, y - pad, text_width_px(text, scale) + 2 * pad, text_height_px(scale) + 2 * pad, box);
  return draw_text(img, x, y, text, c, scale);
}

RgbImage gray_to_rgb(const GrayImage& gray) {
  RgbImage out(gray.width_px, gray.height_px);
  blit_gray_scaled(out, gray, 0, 0, 1);
  return out;
}

void blit_gray_scaled(RgbImage& out, const GrayImage& gray, int x, int y, int factor) noexcept {
  factor = std::max(1, factor);
  for (int j = 0; j < gray.height_px; ++j) {
    const std::uint8_t* src = gray.pixels.data() + static_cast<std::size_t>(j) * static_cast<std::size_t>(gray.width_px);
    for (int fy = 0; fy < factor; ++fy) {
      const int oy = y + j * factor + fy;
      if (oy < 0 || oy >= out.height_px()) continue;
      std::uint8_t* row = out.data() + static_cast<std::size_t>(oy) * static_cast<std::size_t>(out.stride_bytes());
      if (fy > 0 && y + j * factor >= 0 && x >= 0 && x + gray.width_px * factor <= out.width_px()) {
        // Repeat the row just written.
        std::memcpy(row + static_cast<std::size_t>(x) * 3, row - out.stride_bytes() + static_cast<std::ptrdiff_t>(x) * 3,
                    static_cast<std::size_t>(gray.width_px * factor) * 3);
        continue;
      }
      for (int i = 0; i < gray.width_px; ++i) {
        const std::uint8_t v = src[i];
        for (int fx = 0; fx < factor; ++fx) {
          const int ox = x + i * factor + fx;
          if (ox < 0 || ox >= out.width_px()) continue;
          std::uint8_t* p = row + static_cast<std::size_t>(ox) * 3;
          p[0] = p[1] = p[2] = v;
        }
      }
    }
  }
}

RgbImage upscale(const RgbImage& img, int factor) {
  if (factor < 1) throw ConfigError("upscale: factor must be >= 1, got " + std::to_string(factor));
  RgbImage out(img.width_px() * factor, img.height_px() * factor);
  for (int y = 0; y < out.height_px(); ++y)
    for (int x = 0; x < out.width_px(); ++x) out.set(x, y, img.at(x / factor, y / factor));
  return out;
}

}  // namespace mvnav::viz
