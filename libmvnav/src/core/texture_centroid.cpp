#include "mvnav/texture_centroid.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdint>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace mvnav {
namespace {

/// Sums over an interior 16-px wide block of `rows` rows (at most 16) of the squared central
/// differences (twice the gradient): ex = sum gx^2, jx = sum j gx^2 (j the column in the block), ey = sum gy^2,
/// iy = sum i gy^2 (i the row in the block). Every pixel's neighbours must be in the picture.
struct BlockSums {
  std::int64_t ex = 0, jx = 0, ey = 0, iy = 0;
};

#if defined(__SSE2__)
// SSE2 (every x86-64): 16 columns a row, squares and pair sums by pmaddwd, exact in 32 bits
// (a squared difference of two bytes is at most 255^2; 16 rows of 16 of them, times a weight
// of at most 15, stay below 2^31). The row moment comes from running sums:
// sum_i i r_i = (rows - 1) sum_i r_i - sum_{k < rows - 1} sum_{i <= k} r_i.
[[nodiscard]] BlockSums interior16_sums(const std::uint8_t* p, std::ptrdiff_t stride, int rows) noexcept {
  const __m128i zero = _mm_setzero_si128();
  const __m128i jlo = _mm_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7);
  const __m128i jhi = _mm_setr_epi16(8, 9, 10, 11, 12, 13, 14, 15);
  __m128i ex = zero, jx = zero, ey = zero, cum = zero;
  auto load = [](const std::uint8_t* q) { return _mm_loadu_si128(reinterpret_cast<const __m128i*>(q)); };
  for (int i = 0; i < rows; ++i, p += stride) {
    cum = _mm_add_epi32(cum, ey);  // sum over the rows above of the running sums
    const __m128i l = load(p - 1), r = load(p + 1), u = load(p - stride), d = load(p + stride);
    const __m128i gxl = _mm_sub_epi16(_mm_unpacklo_epi8(r, zero), _mm_unpacklo_epi8(l, zero));
    const __m128i gxh = _mm_sub_epi16(_mm_unpackhi_epi8(r, zero), _mm_unpackhi_epi8(l, zero));
    const __m128i gyl = _mm_sub_epi16(_mm_unpacklo_epi8(d, zero), _mm_unpacklo_epi8(u, zero));
    const __m128i gyh = _mm_sub_epi16(_mm_unpackhi_epi8(d, zero), _mm_unpackhi_epi8(u, zero));
    ex = _mm_add_epi32(ex, _mm_add_epi32(_mm_madd_epi16(gxl, gxl), _mm_madd_epi16(gxh, gxh)));
    jx = _mm_add_epi32(jx, _mm_add_epi32(_mm_madd_epi16(gxl, _mm_mullo_epi16(gxl, jlo)),
                                         _mm_madd_epi16(gxh, _mm_mullo_epi16(gxh, jhi))));
    ey = _mm_add_epi32(ey, _mm_add_epi32(_mm_madd_epi16(gyl, gyl), _mm_madd_epi16(gyh, gyh)));
  }
  auto hsum = [](__m128i v) {
    alignas(16) std::int32_t a[4];
    _mm_store_si128(reinterpret_cast<__m128i*>(a), v);
    return static_cast<std::int64_t>(a[0]) + a[1] + a[2] + a[3];
  };
  BlockSums s;
  s.ex = hsum(ex);
  s.jx = hsum(jx);
  s.ey = hsum(ey);
  // cum now holds sum_{k < rows} (sum_{i < k} r_i) = sum_i r_i (rows - 1 - i).
  s.iy = static_cast<std::int64_t>(rows - 1) * s.ey - hsum(cum);
  return s;
}
#else
[[nodiscard]] BlockSums interior16_sums(const std::uint8_t* p, std::ptrdiff_t stride, int rows) noexcept {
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
#endif

}  // namespace

void compute_texture_centroids(const ImageView& luma, MotionField& field, int top_v_px) {
  auto& out = field.mutable_centroids();
  out.clear();
  if (field.empty()) return;
  if (luma.data[0] == nullptr || luma.stride[0] < luma.width_px)
    throw ConfigError("texture centroids: the picture has no luma plane");
  if (luma.width_px != field.width_px() || luma.height_px != field.height_px())
    throw ConfigError(fmt::format("texture centroids: the picture is {}x{} but the field's frame is {}x{}",
                                  luma.width_px, luma.height_px, field.width_px(), field.height_px()));
  const int W = luma.width_px, H = luma.height_px;
  const std::uint8_t* img = luma.data[0];
  const auto stride = static_cast<std::ptrdiff_t>(luma.stride[0]);
  // Below this summed squared gradient (grey levels^2 per pixel of the block, i.e. a mean
  // gradient under ~0.5 level/px: sensor noise) an axis has no texture to weigh.
  constexpr double kMinEnergyPerPx = 0.25;
  // Integer sums of twice the central difference (one-sided differences doubled to match),
  // squared: 4x the squared gradient, exact; the centroids are their ratios.
  out.resize(field.size());
  const auto vectors = field.vectors();
  for (std::size_t i = 0; i < vectors.size(); ++i) {
    const BlockVector& bv = vectors[i];
    out[i] = BlockOffset{};
    if (bv.dst_y < top_v_px) continue;
    const int w = std::max<int>(bv.w, 1), h = std::max<int>(bv.h, 1);
    // Block centre dst is the corner-origin centre (motion_field.hpp): pixels x0 .. x0+w-1.
    const int x0 = bv.dst_x - w / 2, y0 = bv.dst_y - h / 2;
    const int xa = std::max(x0, 0), xb = std::min(x0 + w, W), ya = std::max(y0, 0), yb = std::min(y0 + h, H);
    if (xa >= xb || ya >= yb) continue;
    std::int64_t ex = 0, mx = 0, ey = 0, my = 0;
    if (w == 16 && h <= 16 && x0 >= 1 && x0 + 16 <= W - 1 && y0 >= 1 && y0 + h <= H - 1) {
      // The common case, an interior 16x16 block.
      const BlockSums bs = interior16_sums(img + y0 * stride + x0, stride, yb - ya);
      ex = bs.ex;
      mx = static_cast<std::int64_t>(x0) * bs.ex + bs.jx;
      ey = bs.ey;
      my = static_cast<std::int64_t>(y0) * bs.ey + bs.iy;
    } else {
      // Blocks on the picture border (or of another width): one-sided differences there,
      // doubled to the scale of the central ones. Per row, the columns with both neighbours
      // in one branch-free loop, the picture's first and last column apart.
      const int xc0 = std::max(xa, 1), xc1 = std::min(xb, W - 1);
      for (int y = ya; y < yb; ++y) {
        const std::uint8_t* row = img + y * stride;
        const std::uint8_t* up = y > 0 ? row - stride : row;
        const std::uint8_t* down = y + 1 < H ? row + stride : row;
        const std::int64_t ky2 = (y > 0 && y + 1 < H) ? 1 : 4;
        // Unsigned 32 bits hold a row of up to 255 columns: 255 x 255^2 and 254 x 255 / 2 x 255^2.
        std::uint32_t sy = 0, sx = 0, skx = 0;  // skx: moments about column xc0
        for (int x = xa; x < xb; ++x) {
          const int gy = down[x] - up[x];
          sy += static_cast<std::uint32_t>(gy * gy);
        }
        for (int x = xc0; x < xc1; ++x) {
          const int gx = row[x + 1] - row[x - 1];
          sx += static_cast<std::uint32_t>(gx * gx);
          skx += static_cast<std::uint32_t>(gx * gx * (x - xc0));
        }
        std::int64_t ex_row = sx, mx_row = static_cast<std::int64_t>(skx) + static_cast<std::int64_t>(xc0) * sx;
        if (xa == 0 && W > 1) {
          const std::int64_t gx = 2 * (row[1] - row[0]);
          ex_row += gx * gx;
        }
        if (xb == W && W > 1) {
          const std::int64_t gx = 2 * (row[W - 1] - row[W - 2]);
          ex_row += gx * gx;
          mx_row += gx * gx * (W - 1);
        }
        ex += ex_row;
        mx += mx_row;
        ey += ky2 * static_cast<std::int64_t>(sy);
        my += ky2 * static_cast<std::int64_t>(sy) * y;
      }
    }
    const double area = static_cast<double>(std::max(0, xb - xa) * std::max(0, yb - ya));
    const double min_sum = 4.0 * kMinEnergyPerPx * area;
    BlockOffset& o = out[i];
    // Pixel x's centre is x + 0.5.
    o.dx_px = (area > 0.0 && static_cast<double>(ex) > min_sum)
                  ? static_cast<float>(static_cast<double>(mx) / static_cast<double>(ex) + 0.5 - bv.dst_x)
                  : 0.0f;
    o.dy_px = (area > 0.0 && static_cast<double>(ey) > min_sum)
                  ? static_cast<float>(static_cast<double>(my) / static_cast<double>(ey) + 0.5 - bv.dst_y)
                  : 0.0f;
  }
}

}  // namespace mvnav
