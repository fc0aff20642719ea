#include "mvnav/sim/surface.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace mvnav::sim {

namespace {

/// floor() as an int for |x| < 2^31, without a libm call (SSE2 has no rounding instruction).
inline int floor_int(float x) noexcept {
  const int i = static_cast<int>(x);
  return i - (static_cast<float>(i) > x ? 1 : 0);
}

/// Exact box resampling of one periodic row of n values to m values (m <= n): output i
/// is the mean of the input over [i n/m, (i+1) n/m), the input being piecewise constant.
void box_resample(const float* src, int n, float* dst, int m, int src_step, int dst_step) {
  const double r = static_cast<double>(n) / static_cast<double>(m);
  for (int i = 0; i < m; ++i) {
    const double a = i * r;
    const double b = (i + 1) * r;
    double sum = 0.0;
    for (int k = static_cast<int>(std::floor(a)); static_cast<double>(k) < b; ++k) {
      const double lo = std::max(a, static_cast<double>(k));
      const double hi = std::min(b, static_cast<double>(k + 1));
      if (hi > lo) sum += (hi - lo) * src[static_cast<std::ptrdiff_t>(k % n) * src_step];
    }
    dst[static_cast<std::ptrdiff_t>(i) * dst_step] = static_cast<float>(sum / r);
  }
}

}  // namespace

void Surface::sample_many(std::span<const float> x_m, std::span<const float> y_m, std::span<const float> key,
                          std::span<float> out) const {
  for (std::size_t k = 0; k < out.size(); ++k) out[k] = sample(x_m[k], y_m[k], key[k]);
}

ConstantSurface::ConstantSurface(float reflectance) : reflectance_(reflectance) {
  if (!(reflectance >= 0.0f && reflectance <= 1.0f))
    throw ConfigError(fmt::format("constant surface: reflectance must be in [0, 1], got {}", reflectance));
}

void ConstantSurface::sample_many(std::span<const float>, std::span<const float>, std::span<const float>,
                                  std::span<float> out) const {
  std::fill(out.begin(), out.end(), reflectance_);
}

MipTexture::MipTexture(int width_px, int height_px, std::span<const float> values, double texel_m)
    : texel_m_(texel_m) {
  if (width_px <= 0 || height_px <= 0)
    throw ConfigError(fmt::format("texture: size must be positive, got {}x{}", width_px, height_px));
  if (values.size() != static_cast<std::size_t>(width_px) * static_cast<std::size_t>(height_px))
    throw ConfigError(fmt::format("texture: {} values for a {}x{} image", values.size(), width_px, height_px));
  if (!(texel_m > 0.0) || !std::isfinite(texel_m))
    throw ConfigError(fmt::format("texture: texel size must be a positive number of metres, got {}", texel_m));
  inv_texel_m_ = static_cast<float>(1.0 / texel_m);

  // Unpadded working copy of the current level.
  std::vector<float> cur(values.begin(), values.end());
  for (float& v : cur) v = std::clamp(std::isfinite(v) ? v : 0.0f, 0.0f, 1.0f);
  int w = width_px;
  int h = height_px;
  while (true) {
    Level l;
    l.width = w;
    l.height = h;
    l.stride = w + 1;
    // The period (width_px * texel_m) is the same at every level; only the texel grows.
    l.inv_texel_x = static_cast<float>(w / (width_px * texel_m));
    l.inv_texel_y = static_cast<float>(h / (height_px * texel_m));
    l.inv_width = 1.0f / static_cast<float>(w);
    l.inv_height = 1.0f / static_cast<float>(h);
    l.data.resize(static_cast<std::size_t>(l.stride) * static_cast<std::size_t>(h + 1));
    for (int j = 0; j <= h; ++j) {
      const float* src = cur.data() + static_cast<std::ptrdiff_t>(j % h) * w;
      float* dst = l.data.data() + static_cast<std::ptrdiff_t>(j) * l.stride;
      std::copy(src, src + w, dst);
      dst[w] = src[0];
    }
    levels_.push_back(std::move(l));
    if (w == 1 && h == 1) break;
    const int w2 = std::max(1, (w + 1) / 2);
    const int h2 = std::max(1, (h + 1) / 2);
    std::vector<float> tmp(static_cast<std::size_t>(w2) * static_cast<std::size_t>(h));
    for (int j = 0; j < h; ++j)
      box_resample(cur.data() + static_cast<std::ptrdiff_t>(j) * w, w, tmp.data() + static_cast<std::ptrdiff_t>(j) * w2,
                   w2, 1, 1);
    std::vector<float> next(static_cast<std::size_t>(w2) * static_cast<std::size_t>(h2));
    for (int i = 0; i < w2; ++i) box_resample(tmp.data() + i, h, next.data() + i, h2, w2, w2);
    cur = std::move(next);
    w = w2;
    h = h2;
  }
}

float MipTexture::lod(float footprint_m) const noexcept {
  if (!(footprint_m > 0.0f)) return 0.0f;
  const float l = std::log2(footprint_m * inv_texel_m_);
  return std::clamp(l, 0.0f, static_cast<float>(levels_.size() - 1));
}

float MipTexture::bilinear(const Level& l, float x_m, float y_m) noexcept {
  // Texel centres sit at (i + 0.5) texels; wrap into [0, w) first.
  float u = x_m * l.inv_texel_x - 0.5f;
  float v = y_m * l.inv_texel_y - 0.5f;
  u -= static_cast<float>(floor_int(u * l.inv_width) * l.width);
  v -= static_cast<float>(floor_int(v * l.inv_height) * l.height);
  int i = floor_int(u);
  int j = floor_int(v);
  // Rounding can leave u a hair outside [0, w); clamp the index and the weight.
  i = std::clamp(i, 0, l.width - 1);
  j = std::clamp(j, 0, l.height - 1);
  const float fu = std::clamp(u - static_cast<float>(i), 0.0f, 1.0f);
  const float fv = std::clamp(v - static_cast<float>(j), 0.0f, 1.0f);
  const float* p = l.data.data() + static_cast<std::ptrdiff_t>(j) * l.stride + i;
  const float a = p[0] + fu * (p[1] - p[0]);
  const float b = p[l.stride] + fu * (p[l.stride + 1] - p[l.stride]);
  return a + fv * (b - a);
}

float MipTexture::sample_lod(float x_m, float y_m, float lod) const noexcept {
  const int li = std::clamp(static_cast<int>(lod), 0, static_cast<int>(levels_.size()) - 1);
  const float t = lod - static_cast<float>(li);
  const float a = bilinear(levels_[static_cast<std::size_t>(li)], x_m, y_m);
  if (!(t > 0.0f) || li + 1 >= static_cast<int>(levels_.size())) return a;
  const float b = bilinear(levels_[static_cast<std::size_t>(li + 1)], x_m, y_m);
  return a + t * (b - a);
}

void MipTexture::sample_many(std::span<const float> x_m, std::span<const float> y_m, std::span<const float> lod,
                             std::span<float> out) const noexcept {
  for (std::size_t k = 0; k < out.size(); ++k) out[k] = sample_lod(x_m[k], y_m[k], lod[k]);
}

float MipTexture::texel(int level, int i, int j) const noexcept {
  const Level& l = levels_[static_cast<std::size_t>(std::clamp(level, 0, level_count() - 1))];
  i = ((i % l.width) + l.width) % l.width;
  j = ((j % l.height) + l.height) % l.height;
  return l.data[static_cast<std::size_t>(j) * static_cast<std::size_t>(l.stride) + static_cast<std::size_t>(i)];
}

TextureSurface::TextureSurface(MipTexture texture) : texture_(std::move(texture)) {}

float TextureSurface::sample(float x_m, float y_m, float footprint_m) const {
  return texture_.sample_lod(x_m, y_m, texture_.lod(footprint_m));
}

void TextureSurface::sample_many(std::span<const float> x_m, std::span<const float> y_m, std::span<const float> key,
                                 std::span<float> out) const {
  texture_.sample_many(x_m, y_m, key, out);
}

std::shared_ptr<const Surface> make_image_surface(const GrayImage& image, double texel_m) {
  if (image.width_px <= 0 || image.height_px <= 0 ||
      image.pixels.size() != static_cast<std::size_t>(image.width_px) * static_cast<std::size_t>(image.height_px))
    throw ConfigError("image surface: the image is empty or its size does not match its pixels");
  std::vector<float> v(image.pixels.size());
  for (std::size_t k = 0; k < v.size(); ++k) v[k] = static_cast<float>(image.pixels[k]) / 255.0f;
  return std::make_shared<TextureSurface>(MipTexture(image.width_px, image.height_px, v, texel_m));
}

}  // namespace mvnav::sim
