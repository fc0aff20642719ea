#pragma once
/// @file camera.hpp  The downward-looking camera: its mounting (CameraSetup) and the exact
/// pinhole model derived from it (CameraModel). Thesis Chapter IV, Eq 4.1-4.11.
///
/// Frames:
/// - robot: x forward, y left, z up; origin on the floor under the rotation centre.
/// - camera: x right, y down, z along the optical axis (the usual pinhole frame).
/// The camera sits at (offset_m, 0, height_m) in the robot frame, unrolled, looking
/// forward and pitched down so that its optical axis meets the floor axis_distance_m
/// ahead of the camera's foot point. Pixels follow motion_field.hpp.
#include <Eigen/Core>

#include <numbers>
#include <optional>

namespace mvnav {

/// How the camera is mounted. Defaults are the thesis rig (Table 4.1).
struct CameraSetup {
  double height_m = 0.31;         ///< lens centre above the floor, m (> 0)
  double axis_distance_m = 1.00;  ///< floor distance from the camera's foot point to where the optical axis meets the floor, m (> 0)
  double hfov_rad = 35.5 * std::numbers::pi / 180.0;  ///< horizontal view angle, rad (0, pi)
  double vfov_rad = 27.0 * std::numbers::pi / 180.0;  ///< vertical view angle, rad (0, pi)
  int width_px = 320;             ///< frame width, px (1..kMaxFrameSidePx, motion_field.hpp)
  int height_px = 240;            ///< frame height, px (1..kMaxFrameSidePx)
  double offset_m = 0.34;         ///< camera ahead (+) of the robot's rotation centre, m

  /// Throws ConfigError naming the field when a value is out of range, or when the
  /// bottom image row would not see the floor ahead of the camera.
  void validate() const;
  friend bool operator==(const CameraSetup&, const CameraSetup&) = default;
};

/// Exact pinhole model of a CameraSetup. Immutable; safe for concurrent use.
class CameraModel {
 public:
  /// Precondition: setup.validate() passes (the constructor calls it).
  explicit CameraModel(const CameraSetup& setup);

  [[nodiscard]] const CameraSetup& setup() const noexcept { return setup_; }
  /// Tilt of the optical axis from the vertical, theta = atan(d/h) (Eq 4.1), rad.
  [[nodiscard]] double tilt_rad() const noexcept { return tilt_rad_; }
  /// Depression of the optical axis below the horizontal, alpha = atan(h/d), rad.
  [[nodiscard]] double depression_rad() const noexcept { return std::numbers::pi / 2 - tilt_rad_; }
  /// Focal lengths, px: fx = (W/2)/tan(hfov/2), fy = (H/2)/tan(vfov/2).
  [[nodiscard]] double fx_px() const noexcept { return fx_px_; }
  [[nodiscard]] double fy_px() const noexcept { return fy_px_; }
  /// Principal point, px (the image centre, W/2, H/2).
  [[nodiscard]] Eigen::Vector2d principal_point_px() const noexcept { return {cx_px_, cy_px_}; }
  /// Camera centre in the robot frame, m.
  [[nodiscard]] Eigen::Vector3d position_robot_m() const noexcept { return p_robot_camera_; }
  /// Rotation taking camera-frame directions into the robot frame (R_robot_camera).
  [[nodiscard]] const Eigen::Matrix3d& R_robot_camera() const noexcept { return R_robot_camera_; }

  /// Unit-free viewing ray of a pixel, in the robot frame (not normalised).
  [[nodiscard]] Eigen::Vector3d ray_robot(const Eigen::Vector2d& pixel_px) const noexcept;
  /// Where the pixel's ray meets the plane z = plane_z_m (robot frame, m), or nullopt when
  /// the ray does not descend to it (at or above the horizon).
  [[nodiscard]] std::optional<Eigen::Vector3d> intersect_plane_robot(const Eigen::Vector2d& pixel_px,
                                                                     double plane_z_m = 0.0) const noexcept;
  /// Floor point (z = 0) seen at a pixel, robot frame (x, y) in m; nullopt above the horizon.
  [[nodiscard]] std::optional<Eigen::Vector2d> floor_point_robot(const Eigen::Vector2d& pixel_px) const noexcept;
  /// Pixel at which a robot-frame point appears; nullopt when it is behind the camera.
  /// The pixel may lie outside the frame.
  [[nodiscard]] std::optional<Eigen::Vector2d> project_robot(const Eigen::Vector3d& p_robot_m) const noexcept;
  /// Pixel row of the horizon (v where rays become parallel to the floor), px.
  [[nodiscard]] double horizon_v_px() const noexcept;

 private:
  CameraSetup setup_;
  double tilt_rad_ = 0.0;
  double fx_px_ = 0.0;
  double fy_px_ = 0.0;
  double cx_px_ = 0.0;
  double cy_px_ = 0.0;
  Eigen::Vector3d p_robot_camera_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R_robot_camera_ = Eigen::Matrix3d::Identity();
};

/// Degrees to radians and back (edges only: the library works in radians).
[[nodiscard]] constexpr double deg_to_rad(double deg) noexcept { return deg * std::numbers::pi / 180.0; }
[[nodiscard]] constexpr double rad_to_deg(double rad) noexcept { return rad * 180.0 / std::numbers::pi; }

}  // namespace mvnav
