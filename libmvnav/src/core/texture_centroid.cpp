#include "mvnav/texture_centroid.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>

#include <algorithm>

namespace mvnav {

void compute_texture_centroids(const ImageView& luma, MotionField& field) {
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
  auto px = [&](int x, int y) { return static_cast<int>(img[y * stride + x]); };
  // Below this summed squared gradient (grey levels^2 per pixel of the block, i.e. a mean
  // gradient under ~0.5 level/px: sensor noise) an axis has no texture to weigh.
  constexpr double kMinEnergyPerPx = 0.25;
  out.resize(field.size());
  const auto vectors = field.vectors();
  for (std::size_t i = 0; i < vectors.size(); ++i) {
    const BlockVector& bv = vectors[i];
    const int w = std::max<int>(bv.w, 1), h = std::max<int>(bv.h, 1);
    // Block centre dst is the corner-origin centre (motion_field.hpp): pixels x0 .. x0+w-1.
    const int x0 = bv.dst_x - w / 2, y0 = bv.dst_y - h / 2;
    const int xa = std::max(x0, 0), xb = std::min(x0 + w, W), ya = std::max(y0, 0), yb = std::min(y0 + h, H);
    double ex = 0.0, mx = 0.0, ey = 0.0, my = 0.0;
    for (int y = ya; y < yb; ++y) {
      const int yu = y > 0 ? y - 1 : y, yd = y + 1 < H ? y + 1 : y;
      const double sy = (yd - yu) == 2 ? 0.5 : 1.0;
      const double oy = (y + 0.5) - bv.dst_y;
      for (int x = xa; x < xb; ++x) {
        const int xl = x > 0 ? x - 1 : x, xr = x + 1 < W ? x + 1 : x;
        const double sx = (xr - xl) == 2 ? 0.5 : 1.0;
        const double gx = sx * (px(xr, y) - px(xl, y)), gy = sy * (px(x, yd) - px(x, yu));
        const double wx = gx * gx, wy = gy * gy;
        ex += wx;
        mx += wx * ((x + 0.5) - bv.dst_x);
        ey += wy;
        my += wy * oy;
      }
    }
    const double area = static_cast<double>(std::max(0, xb - xa) * std::max(0, yb - ya));
    BlockOffset& o = out[i];
    o.dx_px = (area > 0.0 && ex > kMinEnergyPerPx * area) ? static_cast<float>(mx / ex) : 0.0f;
    o.dy_px = (area > 0.0 && ey > kMinEnergyPerPx * area) ? static_cast<float>(my / ey) : 0.0f;
  }
}

}  // namespace mvnav
