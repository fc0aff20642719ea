#include "mvnav/camera.hpp"

#include "mvnav/error.hpp"
#include "mvnav/motion_field.hpp"

#include <Eigen/Geometry>

#include <fmt/format.h>

#include <cmath>

namespace mvnav {

void CameraSetup::validate() const {
  auto positive = [](double v, const char* name, const char* unit) {
    if (!(v > 0.0) || !std::isfinite(v))
      throw ConfigError(fmt::format("camera setup: {} must be a positive number of {}, got {}", name, unit, v));
  };
  positive(height_m, "height", "metres");
  positive(axis_distance_m, "axis distance", "metres");
  if (!(hfov_rad > 0.0 && hfov_rad < std::numbers::pi))
    throw ConfigError(fmt::format("camera setup: horizontal view angle must be in (0, 180) degrees, got {}",
                                  rad_to_deg(hfov_rad)));
  if (!(vfov_rad > 0.0 && vfov_rad < std::numbers::pi))
    throw ConfigError(fmt::format("camera setup: vertical view angle must be in (0, 180) degrees, got {}",
                                  rad_to_deg(vfov_rad)));
  if (width_px <= 0 || height_px <= 0 || width_px > kMaxFrameSidePx || height_px > kMaxFrameSidePx)
    throw ConfigError(fmt::format("camera setup: frame size must be 1..{} px each way, got {}x{}", kMaxFrameSidePx,
                                  width_px, height_px));
  if (!std::isfinite(offset_m))
    throw ConfigError("camera setup: camera offset from the rotation centre must be finite");
  const double tilt = std::atan(axis_distance_m / height_m);
  if (tilt - vfov_rad / 2 <= 0.0)
    throw ConfigError(fmt::format(
        "camera setup: the bottom image row looks behind the camera (tilt {:.2f} deg < half the vertical "
        "view angle {:.2f} deg); increase the axis distance or reduce the view angle",
        rad_to_deg(tilt), rad_to_deg(vfov_rad / 2)));
}

CameraModel::CameraModel(const CameraSetup& setup) : setup_(setup) {
  setup_.validate();
  tilt_rad_ = std::atan(setup_.axis_distance_m / setup_.height_m);
  fx_px_ = (setup_.width_px / 2.0) / std::tan(setup_.hfov_rad / 2.0);
  fy_px_ = (setup_.height_px / 2.0) / std::tan(setup_.vfov_rad / 2.0);
  cx_px_ = setup_.width_px / 2.0;
  cy_px_ = setup_.height_px / 2.0;
  p_robot_camera_ = {setup_.offset_m, 0.0, setup_.height_m};
  const double a = depression_rad();
  const Eigen::Vector3d z_cam(std::cos(a), 0.0, -std::sin(a));  // optical axis
  const Eigen::Vector3d x_cam(0.0, -1.0, 0.0);                   // image right = robot right
  const Eigen::Vector3d y_cam = z_cam.cross(x_cam);              // image down
  R_robot_camera_.col(0) = x_cam;
  R_robot_camera_.col(1) = y_cam;
  R_robot_camera_.col(2) = z_cam;
}

Eigen::Vector3d CameraModel::ray_robot(const Eigen::Vector2d& pixel_px) const noexcept {
  const Eigen::Vector3d d_cam((pixel_px.x() - cx_px_) / fx_px_, (pixel_px.y() - cy_px_) / fy_px_, 1.0);
  return R_robot_camera_ * d_cam;
}

std::optional<Eigen::Vector3d> CameraModel::intersect_plane_robot(const Eigen::Vector2d& pixel_px,
                                                                  double plane_z_m) const noexcept {
  const Eigen::Vector3d d = ray_robot(pixel_px);
  const double dz = plane_z_m - p_robot_camera_.z();
  // The plane must lie below the camera and the ray must descend toward it.
  if (!(dz < 0.0) || !(d.z() < -1e-12)) return std::nullopt;
  const double t = dz / d.z();
  return p_robot_camera_ + t * d;
}

std::optional<Eigen::Vector2d> CameraModel::floor_point_robot(const Eigen::Vector2d& pixel_px) const noexcept {
  const auto p = intersect_plane_robot(pixel_px, 0.0);
  if (!p) return std::nullopt;
  return Eigen::Vector2d(p->x(), p->y());
}

std::optional<Eigen::Vector2d> CameraModel::project_robot(const Eigen::Vector3d& p_robot_m) const noexcept {
  const Eigen::Vector3d p_cam = R_robot_camera_.transpose() * (p_robot_m - p_robot_camera_);
  if (!(p_cam.z() > 1e-12)) return std::nullopt;
  return Eigen::Vector2d(cx_px_ + fx_px_ * p_cam.x() / p_cam.z(), cy_px_ + fy_px_ * p_cam.y() / p_cam.z());
}

double CameraModel::horizon_v_px() const noexcept {
  // A ray parallel to the floor makes angle alpha above the optical axis.
  return cy_px_ - fy_px_ * std::tan(depression_rad());
}

}  // namespace mvnav
