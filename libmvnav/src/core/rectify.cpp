#include "mvnav/rectify.hpp"

#include <cmath>
#include <limits>

namespace mvnav {

FieldRectifier::FieldRectifier(const CameraSetup& real)
    : real_(real), ideal_(real.ideal()), identity_(real.is_ideal()) {}

void FieldRectifier::rectify(const MotionField& in, MotionField& out) const {
  out.reset(in.frame_index(), in.time_s(), in.type(), in.width_px(), in.height_px());
  const bool centroids = in.has_centroids();
  const auto& vectors = in.vectors();
  out.reserve(vectors.size());
  out.mutable_centroids().reserve(vectors.size());
  auto to_ideal = [this](const Eigen::Vector2d& px) -> std::optional<Eigen::Vector2d> {
    const auto floor = real_.floor_point_robot(px);
    if (!floor) return std::nullopt;
    return ideal_.project_robot({floor->x(), floor->y(), 0.0});
  };
  constexpr double kMaxPos = std::numeric_limits<std::int16_t>::max() - 1;
  constexpr double kMaxMotion = std::numeric_limits<std::int32_t>::max() / double{kMotionScale} - 1.0;
  for (std::size_t i = 0; i < vectors.size(); ++i) {
    const BlockVector& bv = vectors[i];
    Eigen::Vector2d c = bv.center_px();
    if (centroids) c += Eigen::Vector2d(in.centroids()[i].dx_px, in.centroids()[i].dy_px);
    const auto c_ideal = to_ideal(c);
    const auto r_ideal = to_ideal(c + bv.motion_px());
    if (!c_ideal || !r_ideal) continue;
    const Eigen::Vector2d m = *r_ideal - *c_ideal;
    if (!(std::abs(c_ideal->x()) < kMaxPos && std::abs(c_ideal->y()) < kMaxPos && std::abs(m.x()) < kMaxMotion &&
          std::abs(m.y()) < kMaxMotion))
      continue;
    BlockVector o = bv;
    o.dst_x = static_cast<std::int16_t>(std::lround(c_ideal->x()));
    o.dst_y = static_cast<std::int16_t>(std::lround(c_ideal->y()));
    o.motion_scale = kMotionScale;
    o.motion_x = static_cast<std::int32_t>(std::lround(m.x() * kMotionScale));
    o.motion_y = static_cast<std::int32_t>(std::lround(m.y() * kMotionScale));
    o.src_x = static_cast<std::int16_t>(o.dst_x + std::floor(o.motion_x / double{kMotionScale}));
    o.src_y = static_cast<std::int16_t>(o.dst_y + std::floor(o.motion_y / double{kMotionScale}));
    out.add(o);
    out.mutable_centroids().push_back(BlockOffset{static_cast<float>(c_ideal->x() - o.dst_x),
                                                  static_cast<float>(c_ideal->y() - o.dst_y)});
  }
}

const MotionField& FieldRectifier::apply(const MotionField& in) {
  if (identity_) return in;
  rectify(in, scratch_);
  return scratch_;
}

}  // namespace mvnav
