#pragma once
// Internal to the core: the Lucas-Kanade sums of vector_refine.cpp for an interior 16-px wide
// block, in a portable version and, on x86-64, SSE2 and AVX2 (chosen at run time) versions
// with identical results: the sums are exact integers, so the order of the additions does not
// matter. In a header so that the tests can check each version against the portable one.
#include "texture_centroid_sums.hpp"  // MVNAV_CENTROID_X86, cpu_has_avx2()

#include <cstddef>
#include <cstdint>

namespace mvnav::detail {

/// A block's sums of twice the gradients' products and of its grey levels.
struct LkMoments {
  std::int32_t hxx = 0, hxy = 0, hyy = 0, s = 0, s2 = 0;  // 16x16 px of 8 bits: no overflow
  friend bool operator==(const LkMoments&, const LkMoments&) = default;
};

/// sum gx e, sum gy e, sum e^2 over a block (e in 1/16 grey levels, g twice the gradient).
struct LkSums {
  std::int64_t bx = 0, by = 0, e2 = 0;
  friend bool operator==(const LkSums&, const LkSums&) = default;
};

/// Bilinear weights in 1/128: fx, fy the sub-pixel position, 0..128.
struct LkWeights {
  std::int32_t fx = 0, fy = 0;
};

/// Which of a 16-px window's columns belong to the block: `width` of them from `lead`
/// (lead + width <= 16); the others are stored as 0 and add nothing to any sum. Blocks at the
/// picture's left and right edges (15 px: the outer column has no gradient) and 8-px blocks
/// take the fast path so.
struct LkLanes {
  int lead = 0, width = 16;
  [[nodiscard]] bool has(int x) const noexcept { return x >= lead && x < lead + width; }
};

/// Gradients (twice: central differences), grey levels in 1/16 and the moments of a block of
/// `rows` rows in the 16-px window at `p` (its top-left pixel; every pixel's four neighbours in
/// the picture); gx, gy, iv take 16 values a row.
inline void lk_prepare16_scalar(const std::uint8_t* p, std::ptrdiff_t st, int rows, LkLanes lanes, std::int16_t* gx,
                                std::int16_t* gy, std::int16_t* iv, LkMoments& m) noexcept {
  m = LkMoments{};
  for (int y = 0; y < rows; ++y, p += st)
    for (int x = 0; x < 16; ++x) {
      const bool in = lanes.has(x);
      const std::int32_t ax = in ? p[x + 1] - p[x - 1] : 0, ay = in ? p[x + st] - p[x - st] : 0, v = in ? p[x] : 0;
      gx[16 * y + x] = static_cast<std::int16_t>(ax);
      gy[16 * y + x] = static_cast<std::int16_t>(ay);
      iv[16 * y + x] = static_cast<std::int16_t>(v << 4);
      m.hxx += ax * ax, m.hxy += ax * ay, m.hyy += ay * ay, m.s += v, m.s2 += v * v;
    }
}

/// The sums at sub-pixel weights `k` with the reference block's top-left pixel at `q` (rows
/// `rows` + 1 and 17 columns read): the reference interpolated horizontally then vertically,
/// ((128 - fy) h0 + fy h1 + 512) >> 10 with h = (128 - fx) q[x] + fx q[x + 1].
inline LkSums lk_evaluate16_scalar(const std::uint8_t* q, std::ptrdiff_t rs, int rows, LkLanes lanes,
                                   const std::int16_t* gx, const std::int16_t* gy, const std::int16_t* iv,
                                   LkWeights k) noexcept {
  LkSums s;
  for (int y = 0; y < rows; ++y, q += rs)
    for (int x = 0; x < 16; ++x) {
      if (!lanes.has(x)) continue;
      const std::int32_t h0 = (128 - k.fx) * q[x] + k.fx * q[x + 1];
      const std::int32_t h1 = (128 - k.fx) * q[x + rs] + k.fx * q[x + rs + 1];
      const std::int32_t e = (((128 - k.fy) * h0 + k.fy * h1 + 512) >> 10) - iv[16 * y + x];
      s.bx += gx[16 * y + x] * e, s.by += gy[16 * y + x] * e, s.e2 += e * e;
    }
  return s;
}

#if defined(MVNAV_CENTROID_X86)
// The SIMD versions keep every sum in 32-bit lanes for the whole block: a lane takes at most
// 64 products (SSE2) of |g| <= 255 by |e| <= 4080, or of e^2 <= 4080^2 (1.07e9 < 2^31).
// Horizontal interpolation in 16 bits (at most 128 * 255), vertical by pmaddwd pairs.

/// The lanes' mask, 16-bit lanes: all ones in the block's columns.
inline void lk_lane_masks_sse2(LkLanes lanes, __m128i mask[2]) noexcept {
  const __m128i before = _mm_set1_epi16(static_cast<std::int16_t>(lanes.lead - 1));
  const __m128i after = _mm_set1_epi16(static_cast<std::int16_t>(lanes.lead + lanes.width));
  const __m128i idx[2] = {_mm_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7), _mm_setr_epi16(8, 9, 10, 11, 12, 13, 14, 15)};
  for (int h = 0; h < 2; ++h) mask[h] = _mm_and_si128(_mm_cmpgt_epi16(idx[h], before), _mm_cmplt_epi16(idx[h], after));
}

inline void lk_prepare16_sse2(const std::uint8_t* p, std::ptrdiff_t st, int rows, LkLanes lanes, std::int16_t* gx,
                              std::int16_t* gy, std::int16_t* iv, LkMoments& m) noexcept {
  const __m128i zero = _mm_setzero_si128(), one = _mm_set1_epi16(1);
  __m128i mask[2];
  lk_lane_masks_sse2(lanes, mask);
  __m128i hxx = zero, hxy = zero, hyy = zero, s = zero, s2 = zero;
  const auto lo = [&](__m128i v) { return _mm_unpacklo_epi8(v, zero); };
  const auto hi = [&](__m128i v) { return _mm_unpackhi_epi8(v, zero); };
  for (int y = 0; y < rows; ++y, p += st) {
    const __m128i l = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p - 1));
    const __m128i r = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 1));
    const __m128i u = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p - st));
    const __m128i d = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + st));
    const __m128i c = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
    const __m128i ax[2] = {_mm_and_si128(_mm_sub_epi16(lo(r), lo(l)), mask[0]),
                           _mm_and_si128(_mm_sub_epi16(hi(r), hi(l)), mask[1])};
    const __m128i ay[2] = {_mm_and_si128(_mm_sub_epi16(lo(d), lo(u)), mask[0]),
                           _mm_and_si128(_mm_sub_epi16(hi(d), hi(u)), mask[1])};
    const __m128i v[2] = {_mm_and_si128(lo(c), mask[0]), _mm_and_si128(hi(c), mask[1])};
    for (int h = 0; h < 2; ++h) {
      const std::ptrdiff_t o = 16 * y + 8 * h;
      _mm_storeu_si128(reinterpret_cast<__m128i*>(gx + o), ax[h]);
      _mm_storeu_si128(reinterpret_cast<__m128i*>(gy + o), ay[h]);
      _mm_storeu_si128(reinterpret_cast<__m128i*>(iv + o), _mm_slli_epi16(v[h], 4));
      hxx = _mm_add_epi32(hxx, _mm_madd_epi16(ax[h], ax[h]));
      hxy = _mm_add_epi32(hxy, _mm_madd_epi16(ax[h], ay[h]));
      hyy = _mm_add_epi32(hyy, _mm_madd_epi16(ay[h], ay[h]));
      s = _mm_add_epi32(s, _mm_madd_epi16(v[h], one));
      s2 = _mm_add_epi32(s2, _mm_madd_epi16(v[h], v[h]));
    }
  }
  alignas(16) std::int32_t a[5][4];
  const __m128i all[5] = {hxx, hxy, hyy, s, s2};
  for (int i = 0; i < 5; ++i) _mm_store_si128(reinterpret_cast<__m128i*>(a[i]), all[i]);
  const auto total = [&](int i) { return a[i][0] + a[i][1] + a[i][2] + a[i][3]; };
  m = LkMoments{total(0), total(1), total(2), total(3), total(4)};
}

inline LkSums lk_evaluate16_sse2(const std::uint8_t* q, std::ptrdiff_t rs, int rows, LkLanes lanes,
                                 const std::int16_t* gx, const std::int16_t* gy, const std::int16_t* iv,
                                 LkWeights k) noexcept {
  const __m128i zero = _mm_setzero_si128();
  __m128i mask[2];
  lk_lane_masks_sse2(lanes, mask);
  const __m128i a0 = _mm_set1_epi16(static_cast<std::int16_t>(128 - k.fx)), a1 = _mm_set1_epi16(static_cast<std::int16_t>(k.fx));
  const __m128i wy = _mm_set1_epi32((k.fy << 16) | (128 - k.fy));  // (128 - fy, fy) pairs
  const __m128i half = _mm_set1_epi32(512);
  __m128i sbx = zero, sby = zero, se2 = zero;
  const auto load8 = [&](const std::uint8_t* p) {
    return _mm_unpacklo_epi8(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(p)), zero);
  };
  for (int y = 0; y < rows; ++y, q += rs)
    for (int x = 0; x < 16; x += 8) {
      const std::uint8_t* q0 = q + x;
      const std::uint8_t* q1 = q0 + rs;
      const __m128i h0 = _mm_add_epi16(_mm_mullo_epi16(load8(q0), a0), _mm_mullo_epi16(load8(q0 + 1), a1));
      const __m128i h1 = _mm_add_epi16(_mm_mullo_epi16(load8(q1), a0), _mm_mullo_epi16(load8(q1 + 1), a1));
      const __m128i lo = _mm_srai_epi32(_mm_add_epi32(_mm_madd_epi16(_mm_unpacklo_epi16(h0, h1), wy), half), 10);
      const __m128i hi = _mm_srai_epi32(_mm_add_epi32(_mm_madd_epi16(_mm_unpackhi_epi16(h0, h1), wy), half), 10);
      const std::ptrdiff_t o = 16 * y + x;
      const __m128i e = _mm_and_si128(
          _mm_sub_epi16(_mm_packs_epi32(lo, hi), _mm_loadu_si128(reinterpret_cast<const __m128i*>(iv + o))), mask[x / 8]);
      sbx = _mm_add_epi32(sbx, _mm_madd_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(gx + o)), e));
      sby = _mm_add_epi32(sby, _mm_madd_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(gy + o)), e));
      se2 = _mm_add_epi32(se2, _mm_madd_epi16(e, e));
    }
  alignas(16) std::int32_t a[3][4];
  _mm_store_si128(reinterpret_cast<__m128i*>(a[0]), sbx);
  _mm_store_si128(reinterpret_cast<__m128i*>(a[1]), sby);
  _mm_store_si128(reinterpret_cast<__m128i*>(a[2]), se2);
  LkSums out;
  std::int64_t* t[3] = {&out.bx, &out.by, &out.e2};
  for (int i = 0; i < 3; ++i) *t[i] = static_cast<std::int64_t>(a[i][0]) + a[i][1] + a[i][2] + a[i][3];
  return out;
}

// AVX2: a row's 16 pixels in one register. unpack and pack work within 128-bit lanes, so the
// vertical step's pixel order comes back as it went in.
__attribute__((target("avx2"))) inline __m256i lk_load16_avx2(const std::uint8_t* a) noexcept {
  return _mm256_cvtepu8_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(a)));
}

__attribute__((target("avx2"))) inline __m256i lk_lane_mask_avx2(LkLanes lanes) noexcept {
  const __m256i idx = _mm256_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  return _mm256_and_si256(_mm256_cmpgt_epi16(idx, _mm256_set1_epi16(static_cast<std::int16_t>(lanes.lead - 1))),
                          _mm256_cmpgt_epi16(_mm256_set1_epi16(static_cast<std::int16_t>(lanes.lead + lanes.width)), idx));
}

__attribute__((target("avx2"))) inline void lk_prepare16_avx2(const std::uint8_t* p, std::ptrdiff_t st, int rows,
                                                              LkLanes lanes, std::int16_t* gx, std::int16_t* gy,
                                                              std::int16_t* iv, LkMoments& m) noexcept {
  const __m256i one = _mm256_set1_epi16(1), mask = lk_lane_mask_avx2(lanes);
  __m256i hxx = _mm256_setzero_si256(), hxy = hxx, hyy = hxx, s = hxx, s2 = hxx;
  for (int y = 0; y < rows; ++y, p += st) {
    const __m256i ax = _mm256_and_si256(_mm256_sub_epi16(lk_load16_avx2(p + 1), lk_load16_avx2(p - 1)), mask);
    const __m256i ay = _mm256_and_si256(_mm256_sub_epi16(lk_load16_avx2(p + st), lk_load16_avx2(p - st)), mask);
    const __m256i v = _mm256_and_si256(lk_load16_avx2(p), mask);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(gx + 16 * y), ax);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(gy + 16 * y), ay);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(iv + 16 * y), _mm256_slli_epi16(v, 4));
    hxx = _mm256_add_epi32(hxx, _mm256_madd_epi16(ax, ax));
    hxy = _mm256_add_epi32(hxy, _mm256_madd_epi16(ax, ay));
    hyy = _mm256_add_epi32(hyy, _mm256_madd_epi16(ay, ay));
    s = _mm256_add_epi32(s, _mm256_madd_epi16(v, one));
    s2 = _mm256_add_epi32(s2, _mm256_madd_epi16(v, v));
  }
  alignas(32) std::int32_t a[5][8];
  const __m256i all[5] = {hxx, hxy, hyy, s, s2};
  for (int i = 0; i < 5; ++i) _mm256_store_si256(reinterpret_cast<__m256i*>(a[i]), all[i]);
  std::int32_t t[5] = {0, 0, 0, 0, 0};
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 8; ++j) t[i] += a[i][j];
  m = LkMoments{t[0], t[1], t[2], t[3], t[4]};
}

__attribute__((target("avx2"))) inline LkSums lk_evaluate16_avx2(const std::uint8_t* q, std::ptrdiff_t rs, int rows,
                                                                 LkLanes lanes, const std::int16_t* gx,
                                                                 const std::int16_t* gy, const std::int16_t* iv,
                                                                 LkWeights k) noexcept {
  const __m256i mask = lk_lane_mask_avx2(lanes);
  const __m256i a0 = _mm256_set1_epi16(static_cast<std::int16_t>(128 - k.fx));
  const __m256i a1 = _mm256_set1_epi16(static_cast<std::int16_t>(k.fx));
  const __m256i wy = _mm256_set1_epi32((k.fy << 16) | (128 - k.fy));
  const __m256i half = _mm256_set1_epi32(512);
  __m256i sbx = _mm256_setzero_si256(), sby = sbx, se2 = sbx;
  // Each row's interpolated reference row is the next row's upper one.
  __m256i h0 = _mm256_add_epi16(_mm256_mullo_epi16(lk_load16_avx2(q), a0), _mm256_mullo_epi16(lk_load16_avx2(q + 1), a1));
  for (int y = 0; y < rows; ++y) {
    q += rs;
    const __m256i h1 = _mm256_add_epi16(_mm256_mullo_epi16(lk_load16_avx2(q), a0), _mm256_mullo_epi16(lk_load16_avx2(q + 1), a1));
    const __m256i lo = _mm256_srai_epi32(_mm256_add_epi32(_mm256_madd_epi16(_mm256_unpacklo_epi16(h0, h1), wy), half), 10);
    const __m256i hi = _mm256_srai_epi32(_mm256_add_epi32(_mm256_madd_epi16(_mm256_unpackhi_epi16(h0, h1), wy), half), 10);
    const __m256i e = _mm256_and_si256(
        _mm256_sub_epi16(_mm256_packs_epi32(lo, hi), _mm256_loadu_si256(reinterpret_cast<const __m256i*>(iv + 16 * y))),
        mask);
    sbx = _mm256_add_epi32(sbx, _mm256_madd_epi16(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(gx + 16 * y)), e));
    sby = _mm256_add_epi32(sby, _mm256_madd_epi16(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(gy + 16 * y)), e));
    se2 = _mm256_add_epi32(se2, _mm256_madd_epi16(e, e));
    h0 = h1;
  }
  alignas(32) std::int32_t a[3][8];
  _mm256_store_si256(reinterpret_cast<__m256i*>(a[0]), sbx);
  _mm256_store_si256(reinterpret_cast<__m256i*>(a[1]), sby);
  _mm256_store_si256(reinterpret_cast<__m256i*>(a[2]), se2);
  LkSums out;
  std::int64_t* t[3] = {&out.bx, &out.by, &out.e2};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 8; ++j) *t[i] += a[i][j];
  return out;
}
#endif

/// The fastest versions this CPU runs (`avx2`: cpu_has_avx2(), asked once per field).
inline void lk_prepare16(const std::uint8_t* p, std::ptrdiff_t st, int rows, LkLanes lanes, std::int16_t* gx,
                         std::int16_t* gy, std::int16_t* iv, LkMoments& m, [[maybe_unused]] bool avx2) noexcept {
#if defined(MVNAV_CENTROID_X86)
  if (avx2) lk_prepare16_avx2(p, st, rows, lanes, gx, gy, iv, m);
  else lk_prepare16_sse2(p, st, rows, lanes, gx, gy, iv, m);
#else
  lk_prepare16_scalar(p, st, rows, lanes, gx, gy, iv, m);
#endif
}

inline LkSums lk_evaluate16(const std::uint8_t* q, std::ptrdiff_t rs, int rows, LkLanes lanes, const std::int16_t* gx,
                            const std::int16_t* gy, const std::int16_t* iv, LkWeights k,
                            [[maybe_unused]] bool avx2) noexcept {
#if defined(MVNAV_CENTROID_X86)
  return avx2 ? lk_evaluate16_avx2(q, rs, rows, lanes, gx, gy, iv, k)
              : lk_evaluate16_sse2(q, rs, rows, lanes, gx, gy, iv, k);
#else
  return lk_evaluate16_scalar(q, rs, rows, lanes, gx, gy, iv, k);
#endif
}

}  // namespace mvnav::detail
