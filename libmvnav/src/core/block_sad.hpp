#pragma once
// Internal to the core: the sum of absolute differences vector_refine.cpp's searches and
// reference checks rank matches by. In a header so that the tests can check its fast paths
// (inside, and reaching over the border) against the plain definition.
#include "mvnav/image.hpp"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>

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
    // The block inside, its match reaching over the border (searches near an edge: 12 % of the
    // SADs on a fast arc): the repeated border read through a column index, not per pixel.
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

}  // namespace mvnav::detail
