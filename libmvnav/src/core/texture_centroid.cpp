#include "mvnav/texture_centroid.hpp"

#include "mvnav/error.hpp"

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
    if (w == 16 && x0 >= 1 && x0 + 16 <= W - 1 && y0 >= 1 && y0 + h <= H - 1) {
      // The common case, an interior 16-px wide block: per-column sums of the squared
      // differences across (the column weights applied once per block) and per-row sums of
      // those down; fixed-count loops the compiler vectorises.
      std::uint32_t col[16] = {};
      for (int y = ya; y < yb; ++y) {
        const std::uint8_t* row = img + y * stride + x0;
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
        mx += static_cast<std::int64_t>(col[j]) * (x0 + j);
      }
    } else {
      // Blocks on the picture border (or of another width): one-sided differences there,
      // doubled to the scale of the central ones.
      for (int y = ya; y < yb; ++y) {
        const std::uint8_t* row = img + y * stride;
        const std::uint8_t* up = y > 0 ? row - stride : row;
        const std::uint8_t* down = y + 1 < H ? row + stride : row;
        const std::int64_t ky = (y > 0 && y + 1 < H) ? 1 : 2;
        for (int x = xa; x < xb; ++x) {
          const int l = x > 0 ? x - 1 : x, r = x + 1 < W ? x + 1 : x;
          const std::int64_t kx = (r - l) == 2 ? 1 : 2;
          const std::int64_t gx = kx * (row[r] - row[l]), gy = ky * (down[x] - up[x]);
          ex += gx * gx;
          mx += gx * gx * x;
          ey += gy * gy;
          my += gy * gy * y;
        }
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
