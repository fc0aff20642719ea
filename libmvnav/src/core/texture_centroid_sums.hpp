#pragma once
// Internal to the core: the per-block sums behind compute_texture_centroids() for an
// interior 16-px wide block, in a portable version and, on x86-64, SSE2 (every x86-64 CPU)
// and AVX2 (chosen at run time) versions with identical results. In a header so that the
// tests can check each version against the others and against the definition.
#include <cstddef>
#include <cstdint>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define MVNAV_CENTROID_X86 1
#include <immintrin.h>
#endif

namespace mvnav::detail {

/// Sums over an interior 16-px wide block of `rows` rows (at most 16) of the squared central
/// differences (twice the gradient): ex = sum gx^2, jx = sum j gx^2 (j the column in the
/// block), ey = sum gy^2, iy = sum i gy^2 (i the row in the block). `p` points at the block's
/// top-left pixel; every pixel's four neighbours must be in the picture.
struct BlockSums {
  std::int64_t ex = 0, jx = 0, ey = 0, iy = 0;
  friend bool operator==(const BlockSums&, const BlockSums&) = default;
};

[[nodiscard]] inline BlockSums interior16_sums_scalar(const std::uint8_t* p, std::ptrdiff_t stride, int rows) noexcept {
  BlockSums s;
  for (int i = 0; i < rows; ++i, p += stride) {
    for (int j = 0; j < 16; ++j) {
      const std::int64_t gx = p[j + 1] - p[j - 1], gy = p[j + stride] - p[j - stride];
      s.ex += gx * gx;
      s.jx += gx * gx * j;
      s.ey += gy * gy;
      s.iy += gy * gy * i;
    }
  }
  return s;
}

#if defined(MVNAV_CENTROID_X86)
// The SIMD versions: 16 columns a row; squares and pair sums by pmaddwd, exact in 32 bits (a
// squared difference of two bytes is at most 255^2; 16 rows of 16 of them, times a column
// weight of at most 15, stay below 2^31). The row moment comes from running sums:
// sum_i i r_i = (rows - 1) sum_i r_i - sum_k sum_{i < k} r_i.

[[nodiscard]] inline BlockSums interior16_sums_sse2(const std::uint8_t* p, std::ptrdiff_t stride, int rows) noexcept {
  const __m128i zero = _mm_setzero_si128();
  const __m128i jlo = _mm_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7);
  const __m128i jhi = _mm_setr_epi16(8, 9, 10, 11, 12, 13, 14, 15);
  __m128i ex = zero, jx = zero, ey = zero, cum = zero;
  for (int i = 0; i < rows; ++i, p += stride) {
    cum = _mm_add_epi32(cum, ey);  // the running sums of the rows above
    const __m128i l = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p - 1));
    const __m128i r = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 1));
    const __m128i u = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p - stride));
    const __m128i d = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + stride));
    const __m128i gxl = _mm_sub_epi16(_mm_unpacklo_epi8(r, zero), _mm_unpacklo_epi8(l, zero));
    const __m128i gxh = _mm_sub_epi16(_mm_unpackhi_epi8(r, zero), _mm_unpackhi_epi8(l, zero));
    const __m128i gyl = _mm_sub_epi16(_mm_unpacklo_epi8(d, zero), _mm_unpacklo_epi8(u, zero));
    const __m128i gyh = _mm_sub_epi16(_mm_unpackhi_epi8(d, zero), _mm_unpackhi_epi8(u, zero));
    ex = _mm_add_epi32(ex, _mm_add_epi32(_mm_madd_epi16(gxl, gxl), _mm_madd_epi16(gxh, gxh)));
    jx = _mm_add_epi32(jx, _mm_add_epi32(_mm_madd_epi16(gxl, _mm_mullo_epi16(gxl, jlo)),
                                         _mm_madd_epi16(gxh, _mm_mullo_epi16(gxh, jhi))));
    ey = _mm_add_epi32(ey, _mm_add_epi32(_mm_madd_epi16(gyl, gyl), _mm_madd_epi16(gyh, gyh)));
  }
  alignas(16) std::int32_t a[4][4];
  _mm_store_si128(reinterpret_cast<__m128i*>(a[0]), ex);
  _mm_store_si128(reinterpret_cast<__m128i*>(a[1]), jx);
  _mm_store_si128(reinterpret_cast<__m128i*>(a[2]), ey);
  _mm_store_si128(reinterpret_cast<__m128i*>(a[3]), cum);
  std::int64_t t[4];
  for (int k = 0; k < 4; ++k) t[k] = static_cast<std::int64_t>(a[k][0]) + a[k][1] + a[k][2] + a[k][3];
  return BlockSums{t[0], t[1], t[2], static_cast<std::int64_t>(rows - 1) * t[2] - t[3]};
}

// AVX2: a row's 16 pixels widened to 16-bit lanes in one register (about half the
// instructions of SSE2 per row).
__attribute__((target("avx2"))) inline BlockSums interior16_sums_avx2(const std::uint8_t* p, std::ptrdiff_t stride,
                                                                     int rows) noexcept {
  const __m256i j16 = _mm256_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  __m256i ex = _mm256_setzero_si256(), jx = ex, ey = ex, cum = ex;
  for (int i = 0; i < rows; ++i, p += stride) {
    cum = _mm256_add_epi32(cum, ey);
    const __m256i l = _mm256_cvtepu8_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p - 1)));
    const __m256i r = _mm256_cvtepu8_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 1)));
    const __m256i u = _mm256_cvtepu8_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p - stride)));
    const __m256i d = _mm256_cvtepu8_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p + stride)));
    const __m256i gx = _mm256_sub_epi16(r, l), gy = _mm256_sub_epi16(d, u);
    ex = _mm256_add_epi32(ex, _mm256_madd_epi16(gx, gx));
    jx = _mm256_add_epi32(jx, _mm256_madd_epi16(gx, _mm256_mullo_epi16(gx, j16)));
    ey = _mm256_add_epi32(ey, _mm256_madd_epi16(gy, gy));
  }
  alignas(32) std::int32_t a[4][8];
  _mm256_store_si256(reinterpret_cast<__m256i*>(a[0]), ex);
  _mm256_store_si256(reinterpret_cast<__m256i*>(a[1]), jx);
  _mm256_store_si256(reinterpret_cast<__m256i*>(a[2]), ey);
  _mm256_store_si256(reinterpret_cast<__m256i*>(a[3]), cum);
  std::int64_t t[4] = {0, 0, 0, 0};
  for (int k = 0; k < 4; ++k)
    for (int m = 0; m < 8; ++m) t[k] += a[k][m];
  return BlockSums{t[0], t[1], t[2], static_cast<std::int64_t>(rows - 1) * t[2] - t[3]};
}

/// Whether this CPU runs interior16_sums_avx2().
[[nodiscard]] inline bool cpu_has_avx2() noexcept { return __builtin_cpu_supports("avx2") != 0; }
#else
[[nodiscard]] inline bool cpu_has_avx2() noexcept { return false; }
#endif

/// The fastest version this CPU runs (`avx2`: cpu_has_avx2(), asked once per picture).
[[nodiscard]] inline BlockSums interior16_sums(const std::uint8_t* p, std::ptrdiff_t stride, int rows,
                                               [[maybe_unused]] bool avx2) noexcept {
#if defined(MVNAV_CENTROID_X86)
  return avx2 ? interior16_sums_avx2(p, stride, rows) : interior16_sums_sse2(p, stride, rows);
#else
  return interior16_sums_scalar(p, stride, rows);
#endif
}

}  // namespace mvnav::detail
