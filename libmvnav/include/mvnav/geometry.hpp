#pragma once
/// @file geometry.hpp  Derived camera geometry (thesis Chapter IV, Eq 4.1-4.11, Table 4.2)
/// and the lookup tables of the visual odometry (Eq 5.1): pixel row -> floor distance,
/// pixel column -> bearing, at quarter-pel steps.
///
/// Everything here is the exact pinhole of CameraModel (camera.hpp): columns use
/// fx = (W/2)/tan(hfov/2), rows use fy = (H/2)/tan(vfov/2), the principal point is the
/// image centre (W/2, H/2). Pixels follow motion_field.hpp (u right, v down, origin at the
/// top-left corner). The thesis' image-plane coordinates are x = u - W/2 (right) and
/// y = H/2 - v (up); the conversion happens only inside this file and vodometry.cpp.
#include "mvnav/camera.hpp"
#include "mvnav/export.hpp"

#include <Eigen/Core>

#include <cmath>
#include <cstddef>
#include <optional>
#include <span>
#include <vector>

namespace mvnav {

/// The quantities of Table 4.2, derived from a CameraSetup. A plain value.
///
/// Symbols as in the thesis: h camera height, d axis distance, beta = hfov, lambda = vfov.
/// Distances are from the camera's foot point (the floor point under the lens), in m.
struct CameraGeometry {
  double height_m = 0.0;           ///< h
  double axis_distance_m = 0.0;    ///< d
  double tilt_rad = 0.0;           ///< theta = atan(d/h), tilt of the optical axis from the vertical (Eq 4.1)
  double depression_rad = 0.0;     ///< alpha = atan(h/d) = 90 deg - theta (Eq 4.2)
  double bottom_distance_m = 0.0;  ///< b = h tan(theta - lambda/2), floor distance of the bottom image edge (Eq 4.3)
  double top_distance_m = 0.0;     ///< t = h tan(theta + lambda/2), floor distance of the top image edge (Eq 4.4)
  double slant_bottom_m = 0.0;     ///< o_b = sqrt(h^2 + b^2) (Eq 4.5)
  double slant_axis_m = 0.0;       ///< o_d = sqrt(h^2 + d^2) (Eq 4.6)
  double slant_top_m = 0.0;        ///< o_t = sqrt(h^2 + t^2) (Eq 4.7)
  /// Thesis widths w = 2 o tan(beta/2) (Eq 4.8-4.10): a cone model, exact on the optical
  /// axis (w_d) only; kept because Table 4.2 lists them.
  double width_bottom_m = 0.0;     ///< w_b (Eq 4.8)
  double width_axis_m = 0.0;       ///< w_d (Eq 4.9)
  double width_top_m = 0.0;        ///< w_t (Eq 4.10)
  /// Exact pinhole widths of the floor seen by the bottom/top image edge: the half-width at
  /// a row is its depth along the optical axis times tan(beta/2), and the edge rows' depth
  /// is o cos(lambda/2), so w = 2 o cos(lambda/2) tan(beta/2).
  double exact_width_bottom_m = 0.0;
  double exact_width_top_m = 0.0;
  double focal_px = 0.0;           ///< F = fx = (W/2)/tan(beta/2), the thesis' "focal length 50" (~500 px)
  double focal_y_px = 0.0;         ///< fy = (H/2)/tan(lambda/2), used for rows
  /// v_y = fy tan(alpha) (Eq 4.11 with the row focal length): the vanishing point of forward
  /// motion (the horizon) lies v_y px above the image centre, v_x = 0. 154.9 px for the
  /// thesis rig (Table 4.2: 155 px; F tan(alpha) with F = fx gives 155.3 px).
  double vanishing_y_px = 0.0;
  double horizon_v_px = 0.0;       ///< pixel row of the horizon, H/2 - v_y (negative: above the frame)
  double center_u_px = 0.0;        ///< principal point, W/2
  double center_v_px = 0.0;        ///< principal point, H/2
  int width_px = 0;                ///< W
  int height_px = 0;               ///< H
  double offset_m = 0.0;           ///< camera ahead of the rotation centre (thesis z_c), m
};

/// Derives Table 4.2 from a mounting. Throws ConfigError (via setup.validate()) for an
/// invalid setup. Pure.
[[nodiscard]] MVNAV_API CameraGeometry derive_geometry(const CameraSetup& setup);

/// Precomputed pixel -> floor mapping of one camera setup (Eq 5.1), at the finest motion
/// vector precision.
///
/// Tables hold one entry per quarter pixel (kSubPel = 4) over the frame plus a margin of
/// kMarginPx on each side (a reference position may lie outside the frame). A lookup at a
/// quarter-pel position inside the table range is a plain indexed read, no interpolation;
/// any other position falls back to the exact formula, so every lookup is exact.
/// Rows at or above the horizon see no floor: the tables mark them invalid and lookups
/// return nullopt (no division by zero anywhere).
///
/// Immutable after construction; safe for concurrent readers.
class MVNAV_API LookupTable {
 public:
  static constexpr int kSubPel = 4;      ///< table entries per pixel (quarter-pel)
  static constexpr int kMarginPx = 64;   ///< table range beyond each frame edge, px

  /// Builds the tables. Throws ConfigError for an invalid setup.
  explicit LookupTable(const CameraSetup& setup);

  [[nodiscard]] const CameraSetup& setup() const noexcept { return setup_; }
  [[nodiscard]] const CameraGeometry& geometry() const noexcept { return geometry_; }
  [[nodiscard]] int width_px() const noexcept { return geometry_.width_px; }
  [[nodiscard]] int height_px() const noexcept { return geometry_.height_px; }

  /// Y(v) = h tan(theta + atan(y/fy)), y = H/2 - v (Eq 5.1): the floor distance ahead of
  /// the camera's foot point seen by pixel row v (any column: a pitched, unrolled camera
  /// maps image rows to lines of constant forward distance), m.
  /// Equals CameraModel::floor_point_robot({u, v}).x() - offset_m.
  /// @param v_px  pixel row, sub-pel (exact table read at multiples of 1/kSubPel)
  /// @return nullopt at or above the horizon.
  [[nodiscard]] std::optional<double> distance_m(double v_px) const noexcept {
    if (const auto i = table_index(v_px, v_min_px_, distance_table_m_.size())) return valid(distance_table_m_[*i]);
    return distance_formula_m(v_px);
  }

  /// Lateral floor offset per pixel of column offset at row v, m/px: the floor point of
  /// pixel (u, v) lies (u - W/2) * lateral_m_per_px(v) to the *right* of the camera's
  /// optical plane. Equals (depth of the row's floor points along the optical axis) / fx.
  /// @return nullopt at or above the horizon.
  [[nodiscard]] std::optional<double> lateral_m_per_px(double v_px) const noexcept {
    if (const auto i = table_index(v_px, v_min_px_, lateral_table_m_.size())) return valid(lateral_table_m_[*i]);
    return lateral_formula_m(v_px);
  }

  /// Floor point seen at a pixel, robot frame (x forward from the rotation centre, y left),
  /// m, from the tables: (offset_m + Y(v), -(u - W/2) * lateral_m_per_px(v)).
  /// Agrees with CameraModel::floor_point_robot() to rounding.
  /// @return nullopt at or above the horizon.
  [[nodiscard]] std::optional<Eigen::Vector2d> floor_point_robot(const Eigen::Vector2d& pixel_px) const noexcept {
    const auto y = distance_m(pixel_px.y());
    const auto g = lateral_m_per_px(pixel_px.y());
    if (!y || !g) return std::nullopt;
    return Eigen::Vector2d(geometry_.offset_m + *y, -(pixel_px.x() - geometry_.center_u_px) * *g);
  }

  /// Bearing of image column u in the camera frame, atan((W/2 - u)/fx), rad, positive to
  /// the left (counter-clockwise). The thesis' linear "35.5 deg / 320 px = 0.1109375 deg/px"
  /// is this angle's slope at the centre. For the pitched camera the bearing over the
  /// floor also depends on the row (see vodometry.hpp, estimate_rotation()).
  [[nodiscard]] double column_bearing_rad(double u_px) const noexcept {
    if (const auto i = table_index(u_px, u_min_px_, bearing_table_rad_.size())) return bearing_table_rad_[*i];
    return bearing_formula_rad(u_px);
  }

  /// True when a ray through row v descends to the floor (the row is below the horizon).
  [[nodiscard]] bool row_sees_floor(double v_px) const noexcept;

  /// The exact formulas behind the tables (no table read).
  [[nodiscard]] std::optional<double> distance_formula_m(double v_px) const noexcept;
  [[nodiscard]] std::optional<double> lateral_formula_m(double v_px) const noexcept;
  [[nodiscard]] double bearing_formula_rad(double u_px) const noexcept;

  /// Raw tables (NaN marks an invalid row). Entry k is the value at v = v_min_px() + k/kSubPel
  /// (rows) or u = u_min_px() + k/kSubPel (columns).
  [[nodiscard]] std::span<const double> distance_table_m() const noexcept { return distance_table_m_; }
  [[nodiscard]] std::span<const double> lateral_table_m() const noexcept { return lateral_table_m_; }
  [[nodiscard]] std::span<const double> bearing_table_rad() const noexcept { return bearing_table_rad_; }
  [[nodiscard]] double v_min_px() const noexcept { return v_min_px_; }
  [[nodiscard]] double u_min_px() const noexcept { return u_min_px_; }

 private:
  /// Index of a quarter-pel position inside a table of `size` entries starting at
  /// min_px, or nullopt (off the quarter-pel grid, outside the range, or NaN).
  [[nodiscard]] static std::optional<std::size_t> table_index(double pos_px, double min_px,
                                                              std::size_t size) noexcept {
    const double k = (pos_px - min_px) * kSubPel;
    if (!(k >= 0.0) || !(k < static_cast<double>(size))) return std::nullopt;
    const auto i = static_cast<std::size_t>(k);
    if (static_cast<double>(i) != k) return std::nullopt;
    return i;
  }
  /// A table entry, nullopt when it marks an invalid row (NaN).
  [[nodiscard]] static std::optional<double> valid(double x) noexcept {
    if (std::isnan(x)) return std::nullopt;
    return x;
  }

  CameraSetup setup_;
  CameraGeometry geometry_;
  double sin_a_ = 0.0;  ///< sin(alpha)
  double cos_a_ = 0.0;  ///< cos(alpha)
  double tan_tilt_ = 0.0;  ///< tan(theta)
  double v_min_px_ = 0.0;
  double u_min_px_ = 0.0;
  std::vector<double> distance_table_m_;
  std::vector<double> lateral_table_m_;
  std::vector<double> bearing_table_rad_;
};

}  // namespace mvnav
