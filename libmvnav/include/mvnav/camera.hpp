#pragma once
/// @file camera.hpp  The downward-looking camera: its mounting (CameraSetup), its lens
/// (CameraIntrinsics) and the exact model derived from them (CameraModel). Thesis Chapter
/// IV, Eq 4.1-4.11, extended to calibrated lenses and imperfect mounts.
///
/// Frames:
/// - robot: x forward, y left, z up; origin on the floor under the rotation centre.
/// - camera: x right, y down, z along the optical axis (the usual pinhole frame).
/// The camera sits at (offset_m, lateral_offset_m, height_m) in the robot frame. Its
/// orientation: yawed by yaw_rad about the vertical (+ left), pitched down so that the
/// optical axis meets the floor axis_distance_m ahead of the camera's foot point (along
/// the yawed direction), then rolled by roll_rad about the optical axis (+ = the image's
/// right side down). Pixels follow motion_field.hpp.
#include "mvnav/export.hpp"

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <numbers>
#include <optional>

namespace mvnav {

/// Lens distortion models, as ROS camera_info and OpenCV name them.
enum class DistortionModel : std::uint8_t {
  kNone,         ///< ideal pinhole
  kPlumbBob,     ///< radial-tangential: k1 k2 p1 p2 k3 (OpenCV's default, ROS "plumb_bob")
  kEquidistant,  ///< fisheye: k1 k2 k3 k4 on theta = atan(r) (OpenCV fisheye, ROS "equidistant")
};

/// A calibrated lens: focal lengths, principal point and distortion.
///
/// The principal point is in libmvnav's pixel convention (pixel (0,0) covers [0,1), its
/// centre is (0.5, 0.5)): ROS and OpenCV put that centre at (0, 0), so cx = K[0][2] + 0.5.
struct MVNAV_API CameraIntrinsics {
  double fx_px = 0.0;
  double fy_px = 0.0;
  double cx_px = 0.0;
  double cy_px = 0.0;
  DistortionModel model = DistortionModel::kNone;
  /// plumb_bob: k1 k2 p1 p2 k3; equidistant: k1 k2 k3 k4 (the fifth is 0).
  std::array<double, 5> coeffs{};

  /// Throws ConfigError naming the field for non-positive focal lengths, a non-finite value,
  /// or a distortion too strong to invert over the frame.
  void validate(int width_px, int height_px) const;
  friend bool operator==(const CameraIntrinsics&, const CameraIntrinsics&) = default;
};

/// How the camera is mounted. Defaults are the thesis rig (Table 4.1).
struct MVNAV_API CameraSetup {
  double height_m = 0.31;         ///< lens centre above the floor, m (> 0)
  /// Floor distance from the camera's foot point to where the optical axis meets the floor,
  /// m (>= 0; 0 = looking straight down). See pitch_rad() / set_pitch_rad().
  double axis_distance_m = 1.00;
  double hfov_rad = 35.5 * std::numbers::pi / 180.0;  ///< horizontal view angle, rad (0, pi); unused with intrinsics
  double vfov_rad = 27.0 * std::numbers::pi / 180.0;  ///< vertical view angle, rad (0, pi); unused with intrinsics
  int width_px = 320;             ///< frame width, px (1..kMaxFrameSidePx, motion_field.hpp)
  int height_px = 240;            ///< frame height, px (1..kMaxFrameSidePx)
  double offset_m = 0.34;         ///< camera ahead (+) of the robot's rotation centre, m
  double lateral_offset_m = 0.0;  ///< camera left (+) of the robot's centreline, m
  double yaw_rad = 0.0;           ///< mount yaw about the vertical, rad (+ left)
  double roll_rad = 0.0;          ///< roll about the optical axis, rad (+ = image right side down)
  /// A calibrated lens; when set it replaces the view angles and the centred principal point.
  std::optional<CameraIntrinsics> intrinsics{};

  /// Depression of the optical axis below the horizontal, rad: atan2(h, d); pi/2 = nadir.
  [[nodiscard]] double pitch_rad() const noexcept;
  /// Sets axis_distance_m from a depression angle in (0, pi/2] (keeps the height).
  void set_pitch_rad(double pitch_rad);
  /// True for a centred, undistorted pinhole mounted without yaw, roll or lateral offset:
  /// the camera the lookup table, the classifier and the precipice layout are written for.
  [[nodiscard]] bool is_ideal() const noexcept;
  /// The ideal camera the analysis runs in (FieldRectifier maps vectors into it): same
  /// frame size, height, pitch and forward offset, on the centreline, no yaw or roll, no
  /// distortion, principal point at the centre, view angles from the lens' focal lengths.
  [[nodiscard]] CameraSetup ideal() const;

  /// Throws ConfigError naming the field when a value is out of range, or when no image row
  /// would see the floor.
  void validate() const;
  friend bool operator==(const CameraSetup&, const CameraSetup&) = default;
};

/// Exact model of a CameraSetup: pinhole plus lens distortion, any mount. Immutable; safe
/// for concurrent use.
class MVNAV_API CameraModel {
 public:
  /// Precondition: setup.validate() passes (the constructor calls it).
  explicit CameraModel(const CameraSetup& setup);
  /// Without setup.validate(): for CameraIntrinsics::validate()'s own probe only.
  enum Validation { kValidate, kNoValidation };
  CameraModel(const CameraSetup& setup, Validation validation);

  [[nodiscard]] const CameraSetup& setup() const noexcept { return setup_; }
  /// Tilt of the optical axis from the vertical, theta = atan(d/h) (Eq 4.1), rad.
  [[nodiscard]] double tilt_rad() const noexcept { return tilt_rad_; }
  /// Depression of the optical axis below the horizontal, alpha = atan(h/d), rad.
  [[nodiscard]] double depression_rad() const noexcept { return std::numbers::pi / 2 - tilt_rad_; }
  /// Focal lengths, px: the lens' (intrinsics), else fx = (W/2)/tan(hfov/2), fy = (H/2)/tan(vfov/2).
  [[nodiscard]] double fx_px() const noexcept { return fx_px_; }
  [[nodiscard]] double fy_px() const noexcept { return fy_px_; }
  /// Principal point, px (the lens', else the image centre W/2, H/2).
  [[nodiscard]] Eigen::Vector2d principal_point_px() const noexcept { return {cx_px_, cy_px_}; }
  /// Camera centre in the robot frame, m.
  [[nodiscard]] Eigen::Vector3d position_robot_m() const noexcept { return p_robot_camera_; }
  /// Rotation taking camera-frame directions into the robot frame (R_robot_camera).
  [[nodiscard]] const Eigen::Matrix3d& R_robot_camera() const noexcept { return R_robot_camera_; }

  /// True when the lens distorts (a distortion model with a non-zero coefficient).
  [[nodiscard]] bool distorts() const noexcept { return distorts_; }

  /// Normalised undistorted image coordinates (x/z, y/z in the camera frame) of a pixel;
  /// nullopt where the distortion cannot be inverted (far outside the calibrated frame).
  [[nodiscard]] std::optional<Eigen::Vector2d> undistort(const Eigen::Vector2d& pixel_px) const noexcept;
  /// Pixel of normalised undistorted image coordinates (applies the distortion).
  [[nodiscard]] Eigen::Vector2d distort(const Eigen::Vector2d& normalised) const noexcept;

  /// Unit-free viewing ray of a pixel, in the robot frame (not normalised); nullopt where
  /// the distortion cannot be inverted.
  [[nodiscard]] std::optional<Eigen::Vector3d> ray_robot(const Eigen::Vector2d& pixel_px) const noexcept;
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
  /// Of an ideal camera (undistorted, unrolled); NaN for a nadir camera.
  [[nodiscard]] double horizon_v_px() const noexcept;

 private:
  CameraSetup setup_;
  double tilt_rad_ = 0.0;
  double fx_px_ = 0.0;
  double fy_px_ = 0.0;
  double cx_px_ = 0.0;
  double cy_px_ = 0.0;
  bool distorts_ = false;
  Eigen::Vector3d p_robot_camera_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R_robot_camera_ = Eigen::Matrix3d::Identity();
};

/// Degrees to radians and back (edges only: the library works in radians).
[[nodiscard]] constexpr double deg_to_rad(double deg) noexcept { return deg * std::numbers::pi / 180.0; }
[[nodiscard]] constexpr double rad_to_deg(double rad) noexcept { return rad * 180.0 / std::numbers::pi; }

}  // namespace mvnav
