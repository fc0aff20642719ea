#include "mvnav/texture_centroid.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdint>

namespace mvnav {

namespace {

/// Sums over one row of an interior block: squared central differences across (rx), the same
/// times the column in the block (rxm) and squared differences down (ry). kW > 0: w == kW.
template <int kW>
inline void row_sums(const std::uint8_t* row, const std::uint8_t* up, const std::uint8_t* down, int w,
                     std::int32_t& rx, std::int32_t& rxm, std::int32_t& ry) {
  const int n = kW > 0 ? kW : w;
  for (int j = 0; j < n; ++j) {
    const std::int32_t gx = row[j + 1] - row[j - 1], gy = down[j] - up[j];
    const std::int32_t wx = gx * gx;
    rx += wx;
    rxm += wx * j;
    ry += gy * gy;
  }
}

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
    // Columns with a central difference across: [ia, ib); the picture's first and last column
    // (one-sided, doubled) are added separately.
    const int ia = std::max(xa, 1), ib = std::min(xb, W - 1);
    std::int64_t ex = 0, mx = 0, ey = 0, my = 0;
    if (ib - ia == 16 && xa == ia && xb == ib && ya >= 1 && yb <= H - 1) {
      // The common case, an interior 16-px wide block: per-column sums of the squared
      // differences across (the column weights applied once per block) and per-row sums of
      // those down; fixed-count loops the compiler vectorises.
      std::uint32_t col[16] = {};
      for (int y = ya; y < yb; ++y) {
        const std::uint8_t* row = img + y * stride + ia;
        const std::uint8_t* up = row - stride;
        const std::uint8_t* down = row + stride;
        std::uint32_t ry = 0;
        for (int j = 0; j < 16; ++j) {
          const int gx = row[j + 1] - row[j - 1], gy = down[j] - up[j];
          col[j] += static_cast<std::uint32_t>(gx * gx);
          ry += static_cast<std::uint32_t>(gy * gy);
        }
        ey += ry;
        my += static_cast<std::int64_t>(ry) * y;
      }
      for (int j = 0; j < 16; ++j) {
        ex += col[j];
        mx += static_cast<std::int64_t>(col[j]) * (ia + j);
      }
    } else {
    for (int y = ya; y < yb; ++y) {
      const std::uint8_t* row = img + y * stride;
      const std::uint8_t* up = y > 0 ? row - stride : row;
      const std::uint8_t* down = y + 1 < H ? row + stride : row;
      const std::int64_t ky2 = (y > 0 && y + 1 < H) ? 1 : 4;  // one-sided down: doubled, squared
      std::int32_t rx = 0, rxm = 0, ry = 0;
      if (ib > ia) {
        if (ib - ia == 16)
          row_sums<16>(row + ia, up + ia, down + ia, 16, rx, rxm, ry);  // fixed count: vectorised
        else if (ib - ia <= 64)
          row_sums<0>(row + ia, up + ia, down + ia, ib - ia, rx, rxm, ry);
        else
          for (int x = ia; x < ib; x += 64) {  // wide blocks: 32-bit sums per 64 columns
            std::int32_t a = 0, am = 0, b = 0;
            const int n = std::min(64, ib - x);
            row_sums<0>(row + x, up + x, down + x, n, a, am, b);
            ex += a;
            mx += am + static_cast<std::int64_t>(a) * x;
            ey += ky2 * b;
            my += ky2 * b * y;
          }
      }
      if (ib - ia <= 64) {
        ex += rx;
        mx += rxm + static_cast<std::int64_t>(rx) * ia;
        ey += ky2 * ry;
        my += ky2 * ry * y;
      }
      auto edge_column = [&](int x, int l, int r) {
        const std::int64_t gx = 2 * (row[r] - row[l]), gy = down[x] - up[x];
        ex += gx * gx;
        mx += gx * gx * x;
        ey += ky2 * gy * gy;
        my += ky2 * gy * gy * y;
      };
      if (xa == 0 && W > 1) edge_column(0, 0, 1);
      if (xb == W && W > 1 && W - 1 >= ia) edge_column(W - 1, W - 2, W - 1);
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
