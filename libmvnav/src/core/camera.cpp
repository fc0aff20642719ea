#include "mvnav/camera.hpp"

#include "mvnav/error.hpp"
#include "mvnav/motion_field.hpp"

#include <Eigen/Geometry>

#include <fmt/format.h>

#include <cmath>
#include <limits>

namespace mvnav {

namespace {

constexpr double kHalfPi = std::numbers::pi / 2;
/// Mount angles beyond this are not a floor-looking camera with a small mounting error.
constexpr double kMaxMountAngleRad = std::numbers::pi / 4;

bool has_distortion(const std::optional<CameraIntrinsics>& k) {
  if (!k || k->model == DistortionModel::kNone) return false;
  for (double c : k->coeffs)
    if (c != 0.0) return true;
  return false;
}

/// Plumb-bob distortion of normalised coordinates and its Jacobian (OpenCV's model).
Eigen::Vector2d plumb_bob(const std::array<double, 5>& c, const Eigen::Vector2d& n, Eigen::Matrix2d* jac) {
  const double k1 = c[0], k2 = c[1], p1 = c[2], p2 = c[3], k3 = c[4];
  const double x = n.x(), y = n.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const Eigen::Vector2d d(x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
                          y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y);
  if (jac != nullptr) {
    const double dr = k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2);  // d(radial)/d(r2)
    *jac << radial + 2.0 * x * x * dr + 2.0 * p1 * y + 6.0 * p2 * x, 2.0 * x * y * dr + 2.0 * p1 * x + 2.0 * p2 * y,
        2.0 * x * y * dr + 2.0 * p1 * x + 2.0 * p2 * y, radial + 2.0 * y * y * dr + 6.0 * p1 * y + 2.0 * p2 * x;
  }
  return d;
}

/// Equidistant (fisheye) distortion: theta_d = theta (1 + k1 theta^2 + ... + k4 theta^8).
double fisheye_theta_d(const std::array<double, 5>& c, double theta, double* slope) {
  const double t2 = theta * theta;
  const double poly = 1.0 + t2 * (c[0] + t2 * (c[1] + t2 * (c[2] + t2 * c[3])));
  if (slope != nullptr)
    *slope = 1.0 + t2 * (3.0 * c[0] + t2 * (5.0 * c[1] + t2 * (7.0 * c[2] + t2 * 9.0 * c[3])));
  return theta * poly;
}

}  // namespace

void CameraIntrinsics::validate(int width_px, int height_px) const {
  if (!(fx_px > 0.0) || !(fy_px > 0.0) || !std::isfinite(fx_px) || !std::isfinite(fy_px))
    throw ConfigError(fmt::format("camera intrinsics: focal lengths fx, fy must be positive px, got {}, {}", fx_px, fy_px));
  if (!std::isfinite(cx_px) || !std::isfinite(cy_px))
    throw ConfigError("camera intrinsics: the principal point cx, cy must be finite");
  for (std::size_t i = 0; i < coeffs.size(); ++i)
    if (!std::isfinite(coeffs[i]))
      throw ConfigError(fmt::format("camera intrinsics: distortion coefficient {} must be finite", i + 1));
  if (model == DistortionModel::kEquidistant && coeffs[4] != 0.0)
    throw ConfigError("camera intrinsics: the equidistant model has four coefficients (k1..k4), got a fifth");
  // Every pixel of the frame must have an undistorted ray: check the border, where
  // distortion is strongest, for a round trip.
  CameraSetup s;
  s.width_px = width_px;
  s.height_px = height_px;
  s.intrinsics = *this;
  s.intrinsics->model = model;
  CameraModel probe(s, CameraModel::kNoValidation);
  constexpr int kSteps = 32;
  for (int i = 0; i <= kSteps; ++i) {
    const double f = static_cast<double>(i) / kSteps;
    for (const Eigen::Vector2d& px : {Eigen::Vector2d(f * width_px, 0.0), Eigen::Vector2d(f * width_px, height_px),
                                     Eigen::Vector2d(0.0, f * height_px), Eigen::Vector2d(width_px, f * height_px)}) {
      const auto n = probe.undistort(px);
      if (!n || (probe.distort(*n) - px).norm() > 1e-6)
        throw ConfigError(fmt::format(
            "camera intrinsics: the distortion cannot be inverted at pixel ({:.0f}, {:.0f}) of the {}x{} frame "
            "(coefficients too strong, or for another frame size)",
            px.x(), px.y(), width_px, height_px));
    }
  }
}

double CameraSetup::pitch_rad() const noexcept { return std::atan2(height_m, axis_distance_m); }

void CameraSetup::set_pitch_rad(double pitch) {
  if (!(pitch > 0.0 && pitch <= kHalfPi + 1e-12))
    throw ConfigError(fmt::format("camera setup: pitch must be in (0, 90] degrees below the horizontal, got {}",
                                  rad_to_deg(pitch)));
  axis_distance_m = std::abs(pitch - kHalfPi) < 1e-12 ? 0.0 : height_m / std::tan(pitch);
}

bool CameraSetup::is_ideal() const noexcept {
  return !intrinsics && lateral_offset_m == 0.0 && yaw_rad == 0.0 && roll_rad == 0.0;
}

CameraSetup CameraSetup::ideal() const {
  CameraSetup s = *this;
  if (intrinsics) {
    s.hfov_rad = 2.0 * std::atan(width_px / (2.0 * intrinsics->fx_px));
    s.vfov_rad = 2.0 * std::atan(height_px / (2.0 * intrinsics->fy_px));
  }
  s.intrinsics.reset();
  s.lateral_offset_m = 0.0;
  s.yaw_rad = 0.0;
  s.roll_rad = 0.0;
  return s;
}

void CameraSetup::validate() const {
  auto positive = [](double v, const char* name, const char* unit) {
    if (!(v > 0.0) || !std::isfinite(v))
      throw ConfigError(fmt::format("camera setup: {} must be a positive number of {}, got {}", name, unit, v));
  };
  positive(height_m, "height", "metres");
  if (!(axis_distance_m >= 0.0) || !std::isfinite(axis_distance_m))
    throw ConfigError(fmt::format(
        "camera setup: axis distance must be a non-negative number of metres (0 = looking straight down), got {}",
        axis_distance_m));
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
  if (!std::isfinite(lateral_offset_m))
    throw ConfigError("camera setup: lateral offset from the centreline must be finite");
  if (!(std::abs(yaw_rad) <= kMaxMountAngleRad))
    throw ConfigError(fmt::format("camera setup: mount yaw must be within +-45 degrees, got {}", rad_to_deg(yaw_rad)));
  if (!(std::abs(roll_rad) <= kMaxMountAngleRad))
    throw ConfigError(fmt::format("camera setup: roll must be within +-45 degrees, got {}", rad_to_deg(roll_rad)));
  if (intrinsics) intrinsics->validate(width_px, height_px);
}

CameraModel::CameraModel(const CameraSetup& setup) : CameraModel(setup, kValidate) {}

CameraModel::CameraModel(const CameraSetup& setup, Validation validation) : setup_(setup) {
  if (validation == kValidate) setup_.validate();
  tilt_rad_ = std::atan(setup_.axis_distance_m / setup_.height_m);
  if (setup_.intrinsics) {
    fx_px_ = setup_.intrinsics->fx_px;
    fy_px_ = setup_.intrinsics->fy_px;
    cx_px_ = setup_.intrinsics->cx_px;
    cy_px_ = setup_.intrinsics->cy_px;
  } else {
    fx_px_ = (setup_.width_px / 2.0) / std::tan(setup_.hfov_rad / 2.0);
    fy_px_ = (setup_.height_px / 2.0) / std::tan(setup_.vfov_rad / 2.0);
    cx_px_ = setup_.width_px / 2.0;
    cy_px_ = setup_.height_px / 2.0;
  }
  distorts_ = has_distortion(setup_.intrinsics);
  p_robot_camera_ = {setup_.offset_m, setup_.lateral_offset_m, setup_.height_m};
  const double a = depression_rad();
  const Eigen::Vector3d z_cam(std::cos(a), 0.0, -std::sin(a));  // optical axis
  const Eigen::Vector3d x_cam(0.0, -1.0, 0.0);                   // image right = robot right
  const Eigen::Vector3d y_cam = z_cam.cross(x_cam);              // image down
  Eigen::Matrix3d pitched;
  pitched.col(0) = x_cam;
  pitched.col(1) = y_cam;
  pitched.col(2) = z_cam;
  // Yaw about the robot's vertical, then roll about the optical axis (camera z).
  R_robot_camera_ = Eigen::AngleAxisd(setup_.yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix() * pitched *
                    Eigen::AngleAxisd(setup_.roll_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

Eigen::Vector2d CameraModel::distort(const Eigen::Vector2d& n) const noexcept {
  Eigen::Vector2d d = n;
  if (distorts_) {
    const auto& c = setup_.intrinsics->coeffs;
    if (setup_.intrinsics->model == DistortionModel::kPlumbBob) {
      d = plumb_bob(c, n, nullptr);
    } else {
      const double r = n.norm();
      if (r > 1e-15) d = n * (fisheye_theta_d(c, std::atan(r), nullptr) / r);
    }
  }
  return {cx_px_ + fx_px_ * d.x(), cy_px_ + fy_px_ * d.y()};
}

std::optional<Eigen::Vector2d> CameraModel::undistort(const Eigen::Vector2d& pixel_px) const noexcept {
  const Eigen::Vector2d d((pixel_px.x() - cx_px_) / fx_px_, (pixel_px.y() - cy_px_) / fy_px_);
  if (!distorts_) return d;
  const auto& c = setup_.intrinsics->coeffs;
  constexpr int kMaxIterations = 50;
  constexpr double kTolerance = 1e-14;  // normalised units: ~1e-11 px
  if (setup_.intrinsics->model == DistortionModel::kEquidistant) {
    const double rd = d.norm();
    if (rd < 1e-15) return d;
    // theta_d(theta) = rd, Newton from theta = rd; the model holds for theta < 90 deg only.
    double theta = std::min(rd, 1.5);
    for (int i = 0; i < kMaxIterations; ++i) {
      double slope = 0.0;
      const double f = fisheye_theta_d(c, theta, &slope) - rd;
      if (std::abs(f) < kTolerance) {
        if (!(slope > 0.0) || !(theta >= 0.0 && theta < kHalfPi)) return std::nullopt;
        return d * (std::tan(theta) / rd);
      }
      if (!(slope > 0.0)) return std::nullopt;
      theta -= f / slope;
      if (!(theta >= 0.0 && theta < kHalfPi)) return std::nullopt;
    }
    return std::nullopt;
  }
  Eigen::Vector2d n = d;
  for (int i = 0; i < kMaxIterations; ++i) {
    Eigen::Matrix2d jac;
    const Eigen::Vector2d f = plumb_bob(c, n, &jac) - d;
    const double det = jac.determinant();
    // A non-positive Jacobian: past the fold of the radial polynomial, no unique inverse.
    if (!(det > 0.0)) return std::nullopt;
    if (f.squaredNorm() < kTolerance * kTolerance) return n;
    n -= jac.inverse() * f;
    if (!n.allFinite()) return std::nullopt;
  }
  return std::nullopt;
}

std::optional<Eigen::Vector3d> CameraModel::ray_robot(const Eigen::Vector2d& pixel_px) const noexcept {
  const auto n = undistort(pixel_px);
  if (!n) return std::nullopt;
  return R_robot_camera_ * Eigen::Vector3d(n->x(), n->y(), 1.0);
}

std::optional<Eigen::Vector3d> CameraModel::intersect_plane_robot(const Eigen::Vector2d& pixel_px,
                                                                  double plane_z_m) const noexcept {
  const auto d = ray_robot(pixel_px);
  if (!d) return std::nullopt;
  const double dz = plane_z_m - p_robot_camera_.z();
  // The plane must lie below the camera and the ray must descend toward it.
  if (!(dz < 0.0) || !(d->z() < -1e-12)) return std::nullopt;
  const double t = dz / d->z();
  return p_robot_camera_ + t * *d;
}

std::optional<Eigen::Vector2d> CameraModel::floor_point_robot(const Eigen::Vector2d& pixel_px) const noexcept {
  const auto p = intersect_plane_robot(pixel_px, 0.0);
  if (!p) return std::nullopt;
  return Eigen::Vector2d(p->x(), p->y());
}

std::optional<Eigen::Vector2d> CameraModel::project_robot(const Eigen::Vector3d& p_robot_m) const noexcept {
  const Eigen::Vector3d p_cam = R_robot_camera_.transpose() * (p_robot_m - p_robot_camera_);
  if (!(p_cam.z() > 1e-12)) return std::nullopt;
  return distort(Eigen::Vector2d(p_cam.x() / p_cam.z(), p_cam.y() / p_cam.z()));
}

double CameraModel::horizon_v_px() const noexcept {
  // A ray parallel to the floor makes angle alpha above the optical axis.
  if (tilt_rad_ == 0.0) return std::numeric_limits<double>::quiet_NaN();
  return cy_px_ - fy_px_ * std::tan(depression_rad());
}

}  // namespace mvnav
