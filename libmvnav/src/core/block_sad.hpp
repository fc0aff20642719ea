#pragma once
// Internal to the core: the sums of absolute differences vector_refine.cpp's searches and
// reference checks rank matches by, and the quarter-resolution pictures of its coarse search.
// In a header so that the tests can check the SIMD and border paths against the plain sums.
#include "mvnav/image.hpp"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace mvnav::detail {

inline std::uint8_t clamped_pixel(const ImageView& img, int x, int y) noexcept {
  x = std::clamp(x, 0, img.width_px - 1);
  y = std::clamp(y, 0, img.height_px - 1);
  return img.data[0][static_cast<std::ptrdiff_t>(y) * img.stride[0] + x];
}

inline bool rect_inside(const ImageView& img, int x0, int y0, int w, int h) noexcept {
  return x0 >= 0 && y0 >= 0 && x0 + w <= img.width_px && y0 + h <= img.height_px;
}

/// SAD of the w x h block of `cur` at (x0, y0) against that of `ref` moved by (ox, oy) whole
/// pixels; reads outside either picture repeat its border, as codecs extend it.
inline std::uint32_t block_sad(const ImageView& cur, const ImageView& ref, int x0, int y0, int w, int h, int ox,
                               int oy) noexcept {
  std::uint32_t sad = 0;
  const bool cur_inside = rect_inside(cur, x0, y0, w, h);
  if (cur_inside && rect_inside(ref, x0 + ox, y0 + oy, w, h)) {
#if defined(__SSE2__)
    if (w == 16) {  // the common case, a whole macroblock: 16 pixels per instruction
      __m128i acc = _mm_setzero_si128();
      for (int y = 0; y < h; ++y) {
        const auto* a = cur.data[0] + static_cast<std::ptrdiff_t>(y0 + y) * cur.stride[0] + x0;
        const auto* b = ref.data[0] + static_cast<std::ptrdiff_t>(y0 + oy + y) * ref.stride[0] + x0 + ox;
        acc = _mm_add_epi64(acc, _mm_sad_epu8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(a)),
                                              _mm_loadu_si128(reinterpret_cast<const __m128i*>(b))));
      }
      return static_cast<std::uint32_t>(_mm_cvtsi128_si32(acc) + _mm_cvtsi128_si32(_mm_srli_si128(acc, 8)));
    }
#endif
    for (int y = 0; y < h; ++y) {
      const std::uint8_t* a = cur.data[0] + static_cast<std::ptrdiff_t>(y0 + y) * cur.stride[0] + x0;
      const std::uint8_t* b = ref.data[0] + static_cast<std::ptrdiff_t>(y0 + oy + y) * ref.stride[0] + x0 + ox;
      for (int x = 0; x < w; ++x) sad += static_cast<std::uint32_t>(std::abs(int{a[x]} - int{b[x]}));
    }
    return sad;
  }
  if (cur_inside && w <= 16) {
    // The block inside, its match reaching over the border (searches near an edge): the
    // repeated border read through a column index, not clamped per pixel.
    int xs[16];
    for (int x = 0; x < w; ++x) xs[x] = std::clamp(x0 + ox + x, 0, ref.width_px - 1);
    for (int y = 0; y < h; ++y) {
      const std::uint8_t* a = cur.data[0] + static_cast<std::ptrdiff_t>(y0 + y) * cur.stride[0] + x0;
      const std::uint8_t* b =
          ref.data[0] + static_cast<std::ptrdiff_t>(std::clamp(y0 + oy + y, 0, ref.height_px - 1)) * ref.stride[0];
      for (int x = 0; x < w; ++x) sad += static_cast<std::uint32_t>(std::abs(int{a[x]} - int{b[xs[x]]}));
    }
    return sad;
  }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      sad += static_cast<std::uint32_t>(
          std::abs(int{clamped_pixel(cur, x0 + x, y0 + y)} - int{clamped_pixel(ref, x0 + ox + x, y0 + oy + y)}));
  return sad;
}

/// A picture at a quarter of the resolution (4x4 means), for the coarse search.
struct Quarter {
  int w = 0, h = 0;
  std::vector<std::uint8_t> px;
  explicit Quarter(const ImageView& img) : w(img.width_px / 4), h(img.height_px / 4), px(static_cast<std::size_t>(w * h)) {
    for (int y = 0; y < h; ++y) {
      int x = 0;
#if defined(__SSE2__)
      // Four output pixels per step: the four rows' 16 columns summed in 16 bits, then each
      // group of four columns (pmaddwd by ones, then pairs); the same integers as below.
      const __m128i zero = _mm_setzero_si128(), ones = _mm_set1_epi16(1), eight = _mm_set1_epi32(8);
      for (; 4 * x + 16 <= img.width_px && x + 4 <= w; x += 4) {
        __m128i lo = zero, hi = zero;
        for (int j = 0; j < 4; ++j) {
          const __m128i r = _mm_loadu_si128(reinterpret_cast<const __m128i*>(
              img.data[0] + static_cast<std::ptrdiff_t>(4 * y + j) * img.stride[0] + 4 * x));
          lo = _mm_add_epi16(lo, _mm_unpacklo_epi8(r, zero));
          hi = _mm_add_epi16(hi, _mm_unpackhi_epi8(r, zero));
        }
        const __m128i pl = _mm_madd_epi16(lo, ones), ph = _mm_madd_epi16(hi, ones);  // column pairs
        // (p0+p1, p2+p3, p4+p5, p6+p7): the pairs of pairs, as 32-bit sums
        const __m128i a = _mm_castps_si128(_mm_shuffle_ps(_mm_castsi128_ps(pl), _mm_castsi128_ps(ph), _MM_SHUFFLE(2, 0, 2, 0)));
        const __m128i b = _mm_castps_si128(_mm_shuffle_ps(_mm_castsi128_ps(pl), _mm_castsi128_ps(ph), _MM_SHUFFLE(3, 1, 3, 1)));
        const __m128i q = _mm_srli_epi32(_mm_add_epi32(_mm_add_epi32(a, b), eight), 4);
        const __m128i q8 = _mm_packus_epi16(_mm_packs_epi32(q, zero), zero);
        const int packed = _mm_cvtsi128_si32(q8);
        std::memcpy(&px[static_cast<std::size_t>(y * w + x)], &packed, 4);
      }
#endif
      for (; x < w; ++x) {
        int sum = 0;
        for (int j = 0; j < 4; ++j) {
          const std::uint8_t* row = img.data[0] + static_cast<std::ptrdiff_t>(4 * y + j) * img.stride[0] + 4 * x;
          sum += row[0] + row[1] + row[2] + row[3];
        }
        px[static_cast<std::size_t>(y * w + x)] = static_cast<std::uint8_t>((sum + 8) / 16);
      }
    }
  }
  [[nodiscard]] int at(int x, int y) const { return px[static_cast<std::size_t>(y * w + x)]; }
};

/// Mean absolute difference of `cur` rows [y0, y1) against `ref` moved by (dx, dy); +inf where
/// less than 40 % of the rows' pixels overlap.
inline double band_mad(const Quarter& cur, const Quarter& ref, int y0, int y1, int dx, int dy) {
  const int xa = std::max(0, -dx), xb = std::min(cur.w, ref.w - dx);
  const int ya = std::max(y0, -dy), yb = std::min(y1, ref.h - dy);
  if (xb <= xa || yb <= ya) return std::numeric_limits<double>::infinity();
  const long n = static_cast<long>(xb - xa) * (yb - ya);
  if (n * 10 < static_cast<long>(cur.w) * (y1 - y0) * 4) return std::numeric_limits<double>::infinity();
  long sad = 0;
  for (int y = ya; y < yb; ++y) {
    const std::uint8_t* a = &cur.px[static_cast<std::size_t>(y * cur.w)];
    const std::uint8_t* b = &ref.px[static_cast<std::size_t>((y + dy) * ref.w + dx)];
    int x = xa;
#if defined(__SSE2__)
    __m128i acc = _mm_setzero_si128();  // 16 pixels per instruction, the same integer sum
    for (; x + 16 <= xb; x += 16)
      acc = _mm_add_epi64(acc, _mm_sad_epu8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(a + x)),
                                            _mm_loadu_si128(reinterpret_cast<const __m128i*>(b + x))));
    if (x < xb && xb - xa >= 16) {
      // The last columns: the 16 ending at xb, those already summed masked off in both.
      const __m128i keep = _mm_cmpgt_epi8(_mm_setr_epi8(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15),
                                          _mm_set1_epi8(static_cast<char>(15 - (xb - x))));
      const __m128i ta = _mm_and_si128(_mm_loadu_si128(reinterpret_cast<const __m128i*>(a + xb - 16)), keep);
      const __m128i tb = _mm_and_si128(_mm_loadu_si128(reinterpret_cast<const __m128i*>(b + xb - 16)), keep);
      acc = _mm_add_epi64(acc, _mm_sad_epu8(ta, tb));
      x = xb;
    }
    sad += _mm_cvtsi128_si32(acc) + _mm_cvtsi128_si32(_mm_srli_si128(acc, 8));
#endif
    for (; x < xb; ++x) sad += std::abs(int{a[x]} - int{b[x]});
  }
  return static_cast<double>(sad) / static_cast<double>(n);
}

}  // namespace mvnav::detail
