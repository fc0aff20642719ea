#include "mvnav/texture_centroid.hpp"

#include "mvnav/error.hpp"
#include "texture_centroid_sums.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdint>

namespace mvnav {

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
  const bool avx2 = detail::cpu_has_avx2();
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
    // One row of the block, any width, on the picture border or not: one-sided differences on
    // the picture's border rows and columns, doubled to the scale of the central ones; the
    // columns with both neighbours in one branch-free loop, the first and last column apart.
    const int xc0 = std::max(xa, 1), xc1 = std::min(xb, W - 1);
    auto add_row = [&](int y) {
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
    };
    if (w == 16 && h <= 16 && x0 >= 1 && x0 + 16 <= W - 1) {
      // The common case, a 16 px wide block clear of the picture's sides: its rows with both
      // neighbours (all but a first or last picture row) 16 columns at a time.
      const int ia = std::max(ya, 1), ib = std::min(yb, H - 1);
      if (ib > ia) {
        const detail::BlockSums bs = detail::interior16_sums(img + ia * stride + x0, stride, ib - ia, avx2);
        ex += bs.ex;
        mx += static_cast<std::int64_t>(x0) * bs.ex + bs.jx;
        ey += bs.ey;
        my += static_cast<std::int64_t>(ia) * bs.ey + bs.iy;
      }
      for (int y = ya; y < std::min(ia, yb); ++y) add_row(y);
      for (int y = std::max(ib, ia); y < yb; ++y) add_row(y);
    } else {
      for (int y = ya; y < yb; ++y) add_row(y);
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
