#pragma once
// Test support: motion fields built exactly from the camera model, for property tests.
#include "mvnav/camera.hpp"
#include "mvnav/motion_field.hpp"
#include "mvnav/pose2.hpp"

#include <cmath>
#include <cstdint>

namespace mvnav::testing {

/// The field of a robot motion T_prev_cur = Pose2{dx, dy, dpsi}: for every 16x16 macroblock
/// centre, its floor point now, that point in the previous robot frame, its pixel there, and
/// motion = round((ref - dst) * scale) at motion_scale `scale` (4 = quarter-pel; 65535 makes
/// the rounding negligible: 1/131070 px). src = dst + trunc(motion / scale), as FFmpeg fills it.
/// Blocks without a floor point or a reference are left out.
inline MotionField exact_field(const CameraModel& cam, double dx_m, double dy_m, double dpsi_rad,
                               std::uint16_t scale = 4, PictureType type = PictureType::kP) {
  const auto& s = cam.setup();
  MotionField f(s.width_px, s.height_px);
  f.reset(1, 0.1, type, s.width_px, s.height_px);
  const Pose2 T_prev_cur{dx_m, dy_m, dpsi_rad};
  const double sc = scale;
  for (int r = 0; r < f.mb_rows(); ++r)
    for (int c = 0; c < f.mb_cols(); ++c) {
      const Eigen::Vector2d dst(c * 16 + 8, r * 16 + 8);
      const auto p_cur = cam.floor_point_robot(dst);
      if (!p_cur) continue;
      const Eigen::Vector2d p_prev = T_prev_cur.transform(*p_cur);
      const auto ref = cam.project_robot({p_prev.x(), p_prev.y(), 0.0});
      if (!ref) continue;
      BlockVector v;
      v.source = -1;
      v.dst_x = static_cast<std::int16_t>(dst.x());
      v.dst_y = static_cast<std::int16_t>(dst.y());
      v.motion_scale = scale;
      v.motion_x = static_cast<std::int32_t>(std::lround((ref->x() - dst.x()) * sc));
      v.motion_y = static_cast<std::int32_t>(std::lround((ref->y() - dst.y()) * sc));
      v.src_x = static_cast<std::int16_t>(v.dst_x + v.motion_x / v.motion_scale);
      v.src_y = static_cast<std::int16_t>(v.dst_y + v.motion_y / v.motion_scale);
      f.add(v);
    }
  return f;
}

}  // namespace mvnav::testing
