#include "mvnav/sim/surface.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace mvnav::sim {

namespace {

/// floor() as an int for |x| < 2^31, without a libm call (SSE2 has no rounding instruction).
inline int floor_int(float x) noexcept {
  const int i = static_cast<int>(x);
  return i - (static_cast<float>(i) > x ? 1 : 0);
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

namespace {

int ceil_log2(int n) {
  int k = 0;
  while ((1 << k) < n) ++k;
  return k;
}

/// Periodic Catmull-Rom resampling of one row of n values to m >= n values with the
/// period kept: output j sits at input position (j + 0.5) n / m - 0.5.
void cubic_resample(const float* src, int n, float* dst, int m, int src_step, int dst_step) {
  if (m == n) {
    for (int j = 0; j < n; ++j) dst[static_cast<std::ptrdiff_t>(j) * dst_step] = src[static_cast<std::ptrdiff_t>(j) * src_step];
    return;
  }
  auto at = [&](int i) { return src[static_cast<std::ptrdiff_t>(((i % n) + n) % n) * src_step]; };
  for (int j = 0; j < m; ++j) {
    const double x = (j + 0.5) * n / m - 0.5;
    const int i = static_cast<int>(std::floor(x));
    const double t = x - i;
    const double p0 = at(i - 1), p1 = at(i), p2 = at(i + 1), p3 = at(i + 2);
    const double v = p1 + 0.5 * t * (p2 - p0 + t * (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3 + t * (3.0 * (p1 - p2) + p3 - p0)));
    dst[static_cast<std::ptrdiff_t>(j) * dst_step] = static_cast<float>(std::clamp(v, 0.0, 1.0));
  }
}

/// Raw parameters of the sampling kernels (shared by the scalar and the AVX2 path).
struct Kernel {
  const MipTexture::Texel* data;
  const int* offset;
  int width;       // level 0, power of two
  int height;
  int log2_width;
  int max_level;
  float inv_texel_x;
  float inv_texel_y;
  float origin_u;
  float origin_v;
};

// Texels are 8-bit (reflectance * 255, as a photograph has them), stored in blocks of 8
// rows by 9 units: 8 texels plus a ninth that repeats the first texel of the next block
// to the right (wrapping at the level's edge). Blocks are row-major; texel (x, y) of a
// level w texels wide is at block_x(x) + block_y(y, w). Why:
// - the renderer is bound by memory traffic: 8-bit texels render about twice as fast as
//   16-bit ones (measured at 320x240 on the 2048^2 carpet);
// - a bilinear footprint sits in one or two cache lines whatever direction the robot faces;
// - the block-row stride 9 w is never a power of two (a column of blocks would otherwise
//   fall into one cache set and thrash it);
// - texels (x, y) and (x + 1, y) are always adjacent, so one 32-bit read fetches both
//   taps of a bilinear row.
constexpr int kBlockUnits = 72;  // 8 rows x 9 units
inline int block_x(int x) noexcept { return (x >> 3) * kBlockUnits + (x & 7); }
inline int block_y(int y, int w) noexcept { return (y >> 3) * (9 * w) + (y & 7) * 9; }
constexpr int kTexelBits = 8 * static_cast<int>(sizeof(MipTexture::Texel));
constexpr float kTexelMax = static_cast<float>((1u << kTexelBits) - 1u);
constexpr float kTexelScale = 1.0f / kTexelMax;

inline float tap_scalar(const Kernel& k, float u, float v, int l) noexcept {
  const float s = 1.0f / static_cast<float>(1 << l);  // exact: a power of two
  const float xf = u * s - 0.5f;
  const float yf = v * s - 0.5f;
  // xf, yf >= -0.5 (u, v are wrapped into [0, size)), so truncation of x + 1 is floor + 1.
  const int ix = static_cast<int>(xf + 1.0f) - 1;
  const int iy = static_cast<int>(yf + 1.0f) - 1;
  const float fx = xf - static_cast<float>(ix);
  const float fy = yf - static_cast<float>(iy);
  const int mx = (k.width >> l) - 1;
  const int my = (k.height >> l) - 1;
  const int w = k.width >> l;
  const int base = k.offset[l];
  const int x0 = block_x(ix & mx);
  const int r0 = base + block_y(iy & my, w) + x0;
  const int r1 = base + block_y((iy + 1) & my, w) + x0;
  // (x0 + 1, y) is the next unit (see the layout above).
  const float p00 = kTexelScale * k.data[r0], p10 = kTexelScale * k.data[r0 + 1];
  const float p01 = kTexelScale * k.data[r1], p11 = kTexelScale * k.data[r1 + 1];
  const float a = p00 + fx * (p10 - p00);
  const float b = p01 + fx * (p11 - p01);
  return a + fy * (b - a);
}

inline float sample_scalar(const Kernel& k, float x_m, float y_m, float lod) noexcept {
  float u = x_m * k.inv_texel_x - k.origin_u;
  float v = y_m * k.inv_texel_y - k.origin_v;
  u -= static_cast<float>(k.width) * static_cast<float>(floor_int(u / static_cast<float>(k.width)));
  v -= static_cast<float>(k.height) * static_cast<float>(floor_int(v / static_cast<float>(k.height)));
  const int l0 = std::clamp(static_cast<int>(lod), 0, k.max_level);
  const int l1 = std::min(l0 + 1, k.max_level);
  const float t = std::clamp(lod - static_cast<float>(l0), 0.0f, 1.0f);
  const float a = tap_scalar(k, u, v, l0);
  const float b = tap_scalar(k, u, v, l1);
  return a + t * (b - a);
}

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define MVNAV_SIM_HAVE_AVX2_KERNEL 1

// Vectors go by reference: passing them by value between functions compiled for
// different targets would change the ABI (-Wpsabi).
__attribute__((target("avx2,fma"))) inline void block_x8(const __m256i& x, __m256i& out) noexcept {
  // (x >> 3) * 72 + (x & 7), with 72 b = 64 b + 8 b
  const __m256i b = _mm256_srli_epi32(x, 3);
  out = _mm256_add_epi32(_mm256_add_epi32(_mm256_slli_epi32(b, 6), _mm256_slli_epi32(b, 3)),
                         _mm256_and_si256(x, _mm256_set1_epi32(7)));
}

/// block_y() of eight lanes, lw = log2 of the level width per lane.
__attribute__((target("avx2,fma"))) inline void block_y8(const __m256i& y, const __m256i& lw, __m256i& out) noexcept {
  // (y >> 3) * 9 w + (y & 7) * 9 = 9 (((y >> 3) << lw) + (y & 7))
  const __m256i t = _mm256_add_epi32(_mm256_sllv_epi32(_mm256_srli_epi32(y, 3), lw),
                                     _mm256_and_si256(y, _mm256_set1_epi32(7)));
  out = _mm256_add_epi32(_mm256_slli_epi32(t, 3), t);
}

/// Eight pairs of horizontally adjacent texels as reflectances: one 32-bit read
/// per lane at unit idx gives texel x0 (lowest byte) and x0 + 1 (the next).
__attribute__((target("avx2,fma"))) inline void fetch_pairs8(const MipTexture::Texel* data, const __m256i& idx,
                                                              __m256& left, __m256& right) noexcept {
  const __m256i raw = _mm256_i32gather_epi32(reinterpret_cast<const int*>(data), idx, sizeof(MipTexture::Texel));
  const __m256 scale = _mm256_set1_ps(kTexelScale);
  const __m256i mask = _mm256_set1_epi32(static_cast<int>((1u << kTexelBits) - 1u));
  left = _mm256_mul_ps(_mm256_cvtepi32_ps(_mm256_and_si256(raw, mask)), scale);
  right = _mm256_mul_ps(_mm256_cvtepi32_ps(_mm256_and_si256(_mm256_srli_epi32(raw, kTexelBits), mask)), scale);
}

__attribute__((target("avx2,fma"))) inline void tap_avx2(const Kernel& k, const __m256& u, const __m256& v,
                                                          const __m256i& l, __m256& out) noexcept {
  const __m256i one = _mm256_set1_epi32(1);
  // 2^-l from its exponent bits.
  const __m256 s = _mm256_castsi256_ps(_mm256_slli_epi32(_mm256_sub_epi32(_mm256_set1_epi32(127), l), 23));
  const __m256 half = _mm256_set1_ps(0.5f);
  const __m256 xf = _mm256_fmsub_ps(u, s, half);
  const __m256 yf = _mm256_fmsub_ps(v, s, half);
  const __m256 onef = _mm256_set1_ps(1.0f);
  const __m256i ix = _mm256_sub_epi32(_mm256_cvttps_epi32(_mm256_add_ps(xf, onef)), one);
  const __m256i iy = _mm256_sub_epi32(_mm256_cvttps_epi32(_mm256_add_ps(yf, onef)), one);
  const __m256 fx = _mm256_sub_ps(xf, _mm256_cvtepi32_ps(ix));
  const __m256 fy = _mm256_sub_ps(yf, _mm256_cvtepi32_ps(iy));
  const __m256i mx = _mm256_sub_epi32(_mm256_srlv_epi32(_mm256_set1_epi32(k.width), l), one);
  const __m256i my = _mm256_sub_epi32(_mm256_srlv_epi32(_mm256_set1_epi32(k.height), l), one);
  const __m256i lw = _mm256_sub_epi32(_mm256_set1_epi32(k.log2_width), l);
  // Level l starts at sum_{k<l} 9 (w >> k)(h >> k) / 8 = 3wh/2 - 3 p/2, p = (w >> l)(h >> l)
  // = wh >> 2l (the same as the offset table, without a gather).
  const __m256i p = _mm256_srlv_epi32(_mm256_set1_epi32(k.width * k.height), _mm256_add_epi32(l, l));
  const __m256i base = _mm256_sub_epi32(_mm256_set1_epi32(3 * (k.width * k.height / 2)),
                                        _mm256_add_epi32(p, _mm256_srli_epi32(p, 1)));
  __m256i x0, y0, y1;
  block_x8(_mm256_and_si256(ix, mx), x0);
  block_y8(_mm256_and_si256(iy, my), lw, y0);
  block_y8(_mm256_and_si256(_mm256_add_epi32(iy, one), my), lw, y1);
  const __m256i r0 = _mm256_add_epi32(_mm256_add_epi32(base, y0), x0);
  const __m256i r1 = _mm256_add_epi32(_mm256_add_epi32(base, y1), x0);
  __m256 p00, p10, p01, p11;
  fetch_pairs8(k.data, r0, p00, p10);
  fetch_pairs8(k.data, r1, p01, p11);
  const __m256 a = _mm256_fmadd_ps(fx, _mm256_sub_ps(p10, p00), p00);
  const __m256 b = _mm256_fmadd_ps(fx, _mm256_sub_ps(p11, p01), p01);
  out = _mm256_fmadd_ps(fy, _mm256_sub_ps(b, a), a);
}

__attribute__((target("avx2,fma"))) void sample_many_avx2(const Kernel& k, const float* x, const float* y,
                                                           const float* lod, float* out, std::size_t n) noexcept {
  const __m256 itx = _mm256_set1_ps(k.inv_texel_x);
  const __m256 ity = _mm256_set1_ps(k.inv_texel_y);
  const __m256 ou = _mm256_set1_ps(k.origin_u);
  const __m256 ov = _mm256_set1_ps(k.origin_v);
  const __m256 w = _mm256_set1_ps(static_cast<float>(k.width));
  const __m256 h = _mm256_set1_ps(static_cast<float>(k.height));
  const __m256 iw = _mm256_set1_ps(1.0f / static_cast<float>(k.width));
  const __m256 ih = _mm256_set1_ps(1.0f / static_cast<float>(k.height));
  const __m256i maxl = _mm256_set1_epi32(k.max_level);
  const __m256i zero = _mm256_setzero_si256();
  const __m256 zerof = _mm256_setzero_ps();
  const __m256 onef = _mm256_set1_ps(1.0f);
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    __m256 u = _mm256_fmsub_ps(_mm256_loadu_ps(x + i), itx, ou);
    __m256 v = _mm256_fmsub_ps(_mm256_loadu_ps(y + i), ity, ov);
    // Same arithmetic as the scalar path: u - w floor(u / w) (w a power of two, so u / w == u * iw).
    u = _mm256_fnmadd_ps(w, _mm256_floor_ps(_mm256_mul_ps(u, iw)), u);
    v = _mm256_fnmadd_ps(h, _mm256_floor_ps(_mm256_mul_ps(v, ih)), v);
    const __m256 lf = _mm256_loadu_ps(lod + i);
    const __m256i l0 = _mm256_min_epi32(_mm256_max_epi32(_mm256_cvttps_epi32(lf), zero), maxl);
    const __m256i l1 = _mm256_min_epi32(_mm256_add_epi32(l0, _mm256_set1_epi32(1)), maxl);
    const __m256 t = _mm256_min_ps(_mm256_max_ps(_mm256_sub_ps(lf, _mm256_cvtepi32_ps(l0)), zerof), onef);
    __m256 a, b;
    tap_avx2(k, u, v, l0, a);
    tap_avx2(k, u, v, l1, b);
    _mm256_storeu_ps(out + i, _mm256_fmadd_ps(t, _mm256_sub_ps(b, a), a));
  }
  for (; i < n; ++i) out[i] = sample_scalar(k, x[i], y[i], lod[i]);
}

bool cpu_has_avx2() noexcept {
  static const bool has = [] {
    __builtin_cpu_init();  // needed when first called from a static initialiser
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  }();
  return has;
}
#endif

}  // namespace

MipTexture::MipTexture(int width_px, int height_px, std::span<const float> values, double texel_m, double origin_x_m,
                       double origin_y_m) {
  if (width_px <= 0 || height_px <= 0 || width_px > 16384 || height_px > 16384)
    throw ConfigError(fmt::format("texture: size must be 1..16384 each way, got {}x{}", width_px, height_px));
  if (values.size() != static_cast<std::size_t>(width_px) * static_cast<std::size_t>(height_px))
    throw ConfigError(fmt::format("texture: {} values for a {}x{} image", values.size(), width_px, height_px));
  if (!(texel_m > 0.0) || !std::isfinite(texel_m))
    throw ConfigError(fmt::format("texture: texel size must be a positive number of metres, got {}", texel_m));

  // At least 8 texels each way (the 8x8 blocks), powers of two.
  log2_width_ = std::max(3, ceil_log2(width_px));
  const int log2_height = std::max(3, ceil_log2(height_px));
  width_ = 1 << log2_width_;
  height_ = 1 << log2_height;
  // The period stays width_px * texel_m by height_px * texel_m.
  texel_x_m_ = texel_m * width_px / width_;
  texel_y_m_ = texel_m * height_px / height_;
  inv_texel_x_ = static_cast<float>(1.0 / texel_x_m_);
  inv_texel_y_ = static_cast<float>(1.0 / texel_y_m_);
  inv_lod_texel_ = static_cast<float>(1.0 / (std::sqrt(3.0) * std::sqrt(texel_x_m_ * texel_y_m_)));
  if (!std::isfinite(origin_x_m) || !std::isfinite(origin_y_m)) throw ConfigError("texture: origin must be finite");
  const double ou = origin_x_m / texel_x_m_, ov = origin_y_m / texel_y_m_;
  origin_u_ = static_cast<float>(ou - width_ * std::floor(ou / width_));
  origin_v_ = static_cast<float>(ov - height_ * std::floor(ov / height_));

  std::vector<float> src(values.begin(), values.end());
  for (float& v : src) v = std::clamp(std::isfinite(v) ? v : 0.0f, 0.0f, 1.0f);
  // Level 0, row-major, resampled to the power-of-two size when needed.
  std::vector<float> cur;
  if (width_ == width_px && height_ == height_px) {
    cur = std::move(src);
  } else {
    std::vector<float> tmp(static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_px));
    for (int j = 0; j < height_px; ++j)
      cubic_resample(src.data() + static_cast<std::ptrdiff_t>(j) * width_px, width_px,
                     tmp.data() + static_cast<std::ptrdiff_t>(j) * width_, width_, 1, 1);
    cur.resize(static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_));
    for (int i = 0; i < width_; ++i) cubic_resample(tmp.data() + i, height_px, cur.data() + i, height_, width_, width_);
  }
  // Levels down to 8 texels on the shorter side.
  const int levels = std::min(log2_width_, log2_height) - 2;
  std::size_t total = 0;
  for (int l = 0; l < levels; ++l)
    total += static_cast<std::size_t>(9) * static_cast<std::size_t>(width_ >> l) * static_cast<std::size_t>(height_ >> l) / 8;
  data_.assign(total + 4, 0);  // spare units for the vector path's 32-bit reads
  offset_.resize(static_cast<std::size_t>(levels));
  // (the vector path computes these offsets in closed form: 3wh/2 - 3 (w >> l)(h >> l) / 2)
  std::size_t off = 0;
  for (int l = 0; l < levels; ++l) {
    const int w = width_ >> l;
    const int h = height_ >> l;
    if (l > 0) {  // exact 2x2 box of the level below (row-major working copy)
      std::vector<float> next(static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
      const int pw = 2 * w;
      for (int j = 0; j < h; ++j)
        for (int i = 0; i < w; ++i) {
          const float* p = cur.data() + static_cast<std::ptrdiff_t>(2 * j) * pw + 2 * i;
          next[static_cast<std::size_t>(j) * static_cast<std::size_t>(w) + static_cast<std::size_t>(i)] =
              0.25f * (p[0] + p[1] + p[pw] + p[pw + 1]);
        }
      cur = std::move(next);
    }
    offset_[static_cast<std::size_t>(l)] = static_cast<int>(off);
    auto texel16 = [&](int i, int j) {
      const float v = std::clamp(cur[static_cast<std::size_t>(j) * static_cast<std::size_t>(w) + static_cast<std::size_t>(i)],
                                 0.0f, 1.0f);
      return static_cast<MipTexture::Texel>(kTexelMax * v + 0.5f);
    };
    for (int j = 0; j < h; ++j)
      for (int i = 0; i < w; ++i) {
        const std::size_t at = off + static_cast<std::size_t>(block_x(i) + block_y(j, w));
        data_[at] = texel16(i, j);
        if ((i & 7) == 7) data_[at + 1] = texel16((i + 1) & (w - 1), j);  // the ninth unit
      }
    off += static_cast<std::size_t>(9) * static_cast<std::size_t>(w) * static_cast<std::size_t>(h) / 8;
  }
}

float MipTexture::lod(float footprint_m) const noexcept {
  if (!(footprint_m > 0.0f)) return 0.0f;
  const float l = std::log2(footprint_m * inv_lod_texel_);
  return std::clamp(l, 0.0f, static_cast<float>(offset_.size() - 1));
}

float MipTexture::sample_lod(float x_m, float y_m, float lod) const noexcept {
  const Kernel k{data_.data(), offset_.data(), width_, height_, log2_width_, level_count() - 1, inv_texel_x_,
                 inv_texel_y_, origin_u_, origin_v_};
  return sample_scalar(k, x_m, y_m, lod);
}

void MipTexture::sample_many_scalar(std::span<const float> x_m, std::span<const float> y_m,
                                    std::span<const float> lod, std::span<float> out) const noexcept {
  const Kernel k{data_.data(), offset_.data(), width_, height_, log2_width_, level_count() - 1, inv_texel_x_,
                 inv_texel_y_, origin_u_, origin_v_};
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = sample_scalar(k, x_m[i], y_m[i], lod[i]);
}

void MipTexture::sample_many(std::span<const float> x_m, std::span<const float> y_m, std::span<const float> lod,
                             std::span<float> out) const noexcept {
#ifdef MVNAV_SIM_HAVE_AVX2_KERNEL
  if (cpu_has_avx2()) {
    const Kernel k{data_.data(), offset_.data(), width_, height_, log2_width_, level_count() - 1, inv_texel_x_,
                   inv_texel_y_, origin_u_, origin_v_};
    sample_many_avx2(k, x_m.data(), y_m.data(), lod.data(), out.data(), out.size());
    return;
  }
#endif
  sample_many_scalar(x_m, y_m, lod, out);
}

float MipTexture::texel(int level, int i, int j) const noexcept {
  const int l = std::clamp(level, 0, level_count() - 1);
  const int w = width_ >> l;
  const int h = height_ >> l;
  i = ((i % w) + w) % w;
  j = ((j % h) + h) % h;
  return kTexelScale *
         data_[static_cast<std::size_t>(offset_[static_cast<std::size_t>(l)] + block_x(i) + block_y(j, w))];
}

TextureSurface::TextureSurface(MipTexture texture) : texture_(std::move(texture)) {}

float TextureSurface::sample(float x_m, float y_m, float footprint_m) const {
  return texture_.sample_lod(x_m, y_m, texture_.lod(footprint_m));
}

void TextureSurface::sample_many(std::span<const float> x_m, std::span<const float> y_m, std::span<const float> key,
                                 std::span<float> out) const {
  texture_.sample_many(x_m, y_m, key, out);
}

std::shared_ptr<const Surface> make_image_surface(const GrayImage& image, double texel_m, Tiling tiling) {
  const int w = image.width_px, h = image.height_px;
  if (w <= 0 || h <= 0 || image.pixels.size() != static_cast<std::size_t>(w) * static_cast<std::size_t>(h))
    throw ConfigError("image surface: the image is empty or its size does not match its pixels");
  const bool mirror = tiling == Tiling::kMirror;
  const int tw = mirror ? 2 * w : w, th = mirror ? 2 * h : h;
  std::vector<float> v(static_cast<std::size_t>(tw) * static_cast<std::size_t>(th));
  for (int j = 0; j < th; ++j)
    for (int i = 0; i < tw; ++i) {
      const int si = i < w ? i : 2 * w - 1 - i;  // mirrored copies: i and 2w-1-i show the same texel
      const int sj = j < h ? j : 2 * h - 1 - j;
      v[static_cast<std::size_t>(j) * static_cast<std::size_t>(tw) + static_cast<std::size_t>(i)] =
          static_cast<float>(image.at(si, sj)) / 255.0f;
    }
  // Centre of the (first copy of the) image at the origin.
  return std::make_shared<TextureSurface>(
      MipTexture(tw, th, v, texel_m, -0.5 * w * texel_m, -0.5 * h * texel_m));
}

namespace {

class MovedSurface final : public Surface {
 public:
  MovedSurface(std::shared_ptr<const Surface> inner, double x_m, double y_m, double yaw_rad)
      : inner_(std::move(inner)),
        c_(static_cast<float>(std::cos(yaw_rad))),
        s_(static_cast<float>(std::sin(yaw_rad))),
        x0_(static_cast<float>(x_m)),
        y0_(static_cast<float>(y_m)) {}
  [[nodiscard]] float sample(float x_m, float y_m, float footprint_m) const override {
    return inner_->sample(c_ * x_m - s_ * y_m + x0_, s_ * x_m + c_ * y_m + y0_, footprint_m);
  }
  [[nodiscard]] float filter_key(float footprint_m) const override { return inner_->filter_key(footprint_m); }
  void sample_many(std::span<const float> x_m, std::span<const float> y_m, std::span<const float> key,
                   std::span<float> out) const override {
    thread_local std::vector<float> fx, fy;  // scratch per thread: concurrent readers
    fx.resize(x_m.size());
    fy.resize(x_m.size());
    for (std::size_t k = 0; k < x_m.size(); ++k) {
      fx[k] = c_ * x_m[k] - s_ * y_m[k] + x0_;
      fy[k] = s_ * x_m[k] + c_ * y_m[k] + y0_;
    }
    inner_->sample_many(fx, fy, key, out);
  }

 private:
  std::shared_ptr<const Surface> inner_;
  float c_, s_, x0_, y0_;
};

}  // namespace

std::shared_ptr<const Surface> make_moved_surface(std::shared_ptr<const Surface> inner, double x_m, double y_m,
                                                  double yaw_rad) {
  if (!inner) throw ConfigError("moved surface: the inner surface is null");
  if (!std::isfinite(x_m) || !std::isfinite(y_m) || !std::isfinite(yaw_rad))
    throw ConfigError(fmt::format("moved surface: offset ({}, {}, {}) must be finite", x_m, y_m, yaw_rad));
  return std::make_shared<MovedSurface>(std::move(inner), x_m, y_m, yaw_rad);
}

}  // namespace mvnav::sim
