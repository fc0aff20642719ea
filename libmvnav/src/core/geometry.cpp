#include "mvnav/geometry.hpp"

#include "mvnav/error.hpp"

#include <cmath>
#include <limits>
#include <numbers>

namespace mvnav {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
/// A ray must descend at least this much (per unit of optical-axis depth) to meet the floor;
/// the same guard as CameraModel::intersect_plane_robot().
constexpr double kMinDescent = 1e-12;

}  // namespace

CameraGeometry derive_geometry(const CameraSetup& setup) {
  setup.validate();
  if (!setup.is_ideal())
    throw ConfigError(
        "camera geometry: the setup has a lens model or mount errors; derive it from setup.ideal() and map the "
        "vectors into that camera with FieldRectifier (rectify.hpp)");
  CameraGeometry g;
  const double h = setup.height_m;
  const double d = setup.axis_distance_m;
  const double half_beta = setup.hfov_rad / 2.0;
  const double half_lambda = setup.vfov_rad / 2.0;
  g.height_m = h;
  g.axis_distance_m = d;
  g.tilt_rad = std::atan(d / h);        // Eq 4.1
  g.depression_rad = std::atan(h / d);  // Eq 4.2
  const double omega = g.tilt_rad - half_lambda;
  g.bottom_distance_m = h * std::tan(omega);  // Eq 4.3; negative when the bottom row looks behind the foot point
  const double top_angle = g.tilt_rad + half_lambda;
  // Eq 4.4; a top edge at or above the horizon sees no floor line: infinitely far.
  g.top_distance_m = top_angle < std::numbers::pi / 2 ? h * std::tan(top_angle) : kInf;
  g.slant_bottom_m = std::hypot(h, g.bottom_distance_m);  // Eq 4.5
  g.slant_axis_m = std::hypot(h, d);                      // Eq 4.6
  g.slant_top_m = std::hypot(h, g.top_distance_m);        // Eq 4.7
  const double tan_half_beta = std::tan(half_beta);
  g.width_bottom_m = 2.0 * g.slant_bottom_m * tan_half_beta;  // Eq 4.8
  g.width_axis_m = 2.0 * g.slant_axis_m * tan_half_beta;      // Eq 4.9
  g.width_top_m = 2.0 * g.slant_top_m * tan_half_beta;        // Eq 4.10
  g.exact_width_bottom_m = g.width_bottom_m * std::cos(half_lambda);
  g.exact_width_top_m = g.width_top_m * std::cos(half_lambda);
  g.focal_px = (setup.width_px / 2.0) / tan_half_beta;
  g.focal_y_px = (setup.height_px / 2.0) / std::tan(half_lambda);
  g.vanishing_y_px = g.focal_y_px * std::tan(g.depression_rad);  // Eq 4.11
  g.center_u_px = setup.width_px / 2.0;
  g.center_v_px = setup.height_px / 2.0;
  g.horizon_v_px = g.center_v_px - g.vanishing_y_px;
  g.width_px = setup.width_px;
  g.height_px = setup.height_px;
  g.offset_m = setup.offset_m;
  return g;
}

LookupTable::LookupTable(const CameraSetup& setup) : setup_(setup), geometry_(derive_geometry(setup)) {
  sin_a_ = std::sin(geometry_.depression_rad);
  cos_a_ = std::cos(geometry_.depression_rad);
  tan_tilt_ = std::tan(geometry_.tilt_rad);
  v_min_px_ = -static_cast<double>(kMarginPx);
  u_min_px_ = -static_cast<double>(kMarginPx);
  const auto rows = static_cast<std::size_t>((geometry_.height_px + 2 * kMarginPx) * kSubPel + 1);
  const auto cols = static_cast<std::size_t>((geometry_.width_px + 2 * kMarginPx) * kSubPel + 1);
  distance_table_m_.resize(rows);
  lateral_table_m_.resize(rows);
  for (std::size_t k = 0; k < rows; ++k) {
    const double v = v_min_px_ + static_cast<double>(k) / kSubPel;
    distance_table_m_[k] = distance_formula_m(v).value_or(kNaN);
    lateral_table_m_[k] = lateral_formula_m(v).value_or(kNaN);
  }
  bearing_table_rad_.resize(cols);
  for (std::size_t k = 0; k < cols; ++k)
    bearing_table_rad_[k] = bearing_formula_rad(u_min_px_ + static_cast<double>(k) / kSubPel);
}

bool LookupTable::row_sees_floor(double v_px) const noexcept {
  // Ray (camera frame) (xn, yn, 1) has robot-frame z component -(sin a + yn cos a).
  const double yn = (v_px - geometry_.center_v_px) / geometry_.focal_y_px;
  return sin_a_ + yn * cos_a_ > kMinDescent;
}

std::optional<double> LookupTable::distance_formula_m(double v_px) const noexcept {
  if (!row_sees_floor(v_px)) return std::nullopt;
  const double y = geometry_.center_v_px - v_px;  // thesis image plane: centre origin, y up
  // Eq 5.1, h tan(theta + atan(y/fy)), by the tangent's addition formula: no tan or atan,
  // since refined vectors fall between the table's rows.
  const double u = y / geometry_.focal_y_px;
  return geometry_.height_m * (tan_tilt_ + u) / (1.0 - tan_tilt_ * u);
}

std::optional<double> LookupTable::lateral_formula_m(double v_px) const noexcept {
  if (!row_sees_floor(v_px)) return std::nullopt;
  const double yn = (v_px - geometry_.center_v_px) / geometry_.focal_y_px;
  // Depth along the optical axis of the row's floor points: h / (sin a + yn cos a).
  return geometry_.height_m / (sin_a_ + yn * cos_a_) / geometry_.focal_px;
}

double LookupTable::bearing_formula_rad(double u_px) const noexcept {
  return std::atan((geometry_.center_u_px - u_px) / geometry_.focal_px);
}

}  // namespace mvnav
