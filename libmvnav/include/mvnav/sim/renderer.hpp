#pragma once
/// @file renderer.hpp  Renders what the camera (camera.hpp) sees of a flat floor.
///
/// Physically honest by construction:
/// - every sample is the exact intersection of its pixel ray with the floor plane
///   (CameraModel::intersect_plane_robot), or with the lower floor beyond an edge;
/// - each pixel is the mean of a stratified grid of samples over its square area (a box
///   filter, as a sensor with full fill factor integrates light). Rows that see the floor
///   at a grazing angle get more samples down the pixel, because their footprint is
///   stretched along the viewing direction (see RenderQuality);
/// - each sample is itself filtered by the surface over the floor footprint of its share
///   of the pixel (Surface::filter_key), so fine texture never aliases.
///
/// Speed: the camera is rigid and the floor flat, so the robot-frame floor point and
/// footprint of every sample never change. They are tabulated once; a frame only applies
/// the 2-D pose to the table and samples the surface.
#include "mvnav/camera.hpp"
#include "mvnav/export.hpp"
#include "mvnav/pose2.hpp"
#include "mvnav/sim/surface.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <vector>

namespace mvnav::sim {

/// How finely each pixel is integrated.
///
/// A pixel of image row v gets samples_u samples across and
/// nv = clamp(round(samples_u * a / 2), 1, max_samples_v) down, on a stratified grid, where
/// a is the row's anisotropy (floor footprint length / width at the centre column: 1.9 at
/// the bottom, 3.4 in the middle, 15 at the top row of the thesis camera). Each sample is
/// filtered over the larger side of its cell's floor footprint. With the defaults a
/// sample's filter is about one pixel wide across the row, so a pixel responds like the
/// pixel box blurred by a one-pixel box across the row (standard deviation 0.41 px instead
/// of 0.29 px, like a sensor behind an optical low-pass filter) and 0.29-0.3 px down it;
/// the cap blurs the top rows more. samples_u = 4 halves the extra blur at four times the
/// cost (docs/decisions.md).
struct MVNAV_API RenderQuality {
  int samples_u = 2;      ///< samples across a pixel (1..8)
  int max_samples_v = 8;  ///< cap on samples down a pixel (1..32)
  void validate() const;
  friend bool operator==(const RenderQuality&, const RenderQuality&) = default;
};

/// What lies beyond a floor edge.
enum class EdgeKind : std::uint8_t {
  kDrop,   ///< a lower floor (same surface) drop_m below: a step down, a stairwell
  kVoid,   ///< nothing: a dark hole
  kPaper,  ///< white paper at floor level (the thesis' simulated precipice, Table 7.5)
};

/// A straight floor edge, fixed in the start frame.
///
/// With c0 the camera's foot point at the start, (offset_m, 0), and n = (cos a, sin a) for
/// a = angle_rad, the edge is the line n . (p - c0) = distance_m; the floor continues where
/// n . (p - c0) < distance_m. angle 0 means the edge crosses the start heading at right
/// angles; a robot driving straight ahead meets an edge of angle a at a from the
/// perpendicular (the thesis' side approach is a = 40 deg).
struct MVNAV_API FloorEdge {
  double distance_m = 1.0;         ///< perpendicular distance from c0 to the edge, m (finite)
  double angle_rad = 0.0;          ///< edge normal direction from the start heading, CCW, rad
  EdgeKind kind = EdgeKind::kDrop;
  double drop_m = 0.20;            ///< depth of the lower floor (kDrop), m (> 0)
  float lower_gain = 1.0f;         ///< reflectance factor of the lower floor, [0, 1]
  float void_reflectance = 0.0f;   ///< what a void looks like (kVoid), [0, 1]
  float paper_reflectance = 0.92f; ///< the paper beyond the edge (kPaper), [0, 1]
  /// The vertical face of a drop. It faces away from a camera on the near side, so it is
  /// seen only from a camera already beyond the edge; uniform, [0, 1].
  float face_reflectance = 0.25f;

  void validate() const;
  /// Signed distance of the start-frame point p from the edge line, m: positive on the
  /// floor's side (the edge is ahead of p), negative beyond the edge.
  [[nodiscard]] double signed_distance_m(const Eigen::Vector2d& p_start_m, double camera_offset_m) const noexcept;
};

/// A textureless (uniform) rectangle lying on the floor, fixed in the start frame.
struct MVNAV_API FloorRect {
  double center_x_m = 1.0;   ///< centre, start frame, m
  double center_y_m = 0.0;
  double length_m = 0.3;     ///< side along the rectangle's own x axis, m (> 0)
  double width_m = 0.3;      ///< side along its own y axis, m (> 0)
  double angle_rad = 0.0;    ///< rotation of its x axis from the start heading, CCW, rad
  float reflectance = 0.6f;  ///< [0, 1]
  void validate() const;
  /// True when the start-frame point lies inside (borders included).
  [[nodiscard]] bool contains(double x_m, double y_m) const noexcept;
};

/// Everything about the scene except the floor surface and the sensor.
struct MVNAV_API SceneParams {
  CameraSetup camera{};             ///< the camera and frame size (thesis rig by default)
  RenderQuality quality{};          ///< anti-aliasing
  std::optional<FloorEdge> edge{};  ///< a precipice, or none
  std::vector<FloorRect> rects{};  ///< drawn on the upper floor, later ones on top
  float sky_reflectance = 0.0f;    ///< for rays at or above the horizon, [0, 1]
  /// Throws ConfigError naming the field.
  void validate() const;
};

/// The floor renderer. Holds precomputed sample tables plus scratch buffers: not
/// thread-safe (use one renderer per thread; the surface may be shared).
class MVNAV_API FloorRenderer {
 public:
  /// Throws ConfigError when the scene is invalid or the surface is null.
  FloorRenderer(const SceneParams& scene, std::shared_ptr<const Surface> surface);

  /// Renders the floor seen from robot pose T_start_robot (rotation centre) as reflectance
  /// in [0, 1], row-major width x height, into `out` (resized).
  void render(const Pose2& pose, std::vector<float>& out);
  /// Renders the mean image over several poses (motion blur: the poses spread over the
  /// exposure). Precondition: poses is not empty.
  void render(std::span<const Pose2> poses, std::vector<float>& out);

  /// The camera model the renderer casts its rays with.
  [[nodiscard]] const CameraModel& camera() const noexcept { return camera_; }
  [[nodiscard]] const SceneParams& scene() const noexcept { return scene_; }
  [[nodiscard]] const Surface& surface() const noexcept { return *surface_; }
  /// Samples per frame (the cost measure), and per pixel of image row v.
  [[nodiscard]] std::size_t sample_count() const noexcept { return rx_.size(); }
  [[nodiscard]] int samples_per_pixel(int v) const noexcept;

 private:
  void render_add(const Pose2& pose, float weight, std::vector<float>& acc);

  SceneParams scene_;
  CameraModel camera_;
  std::shared_ptr<const Surface> surface_;
  int width_ = 0;
  int height_ = 0;
  // Per image row: first sample index and samples per pixel.
  std::vector<std::size_t> row_begin_{};
  std::vector<int> row_spp_{};
  std::vector<std::uint8_t> row_has_sky_{};
  // Per sample (robot frame, constant): upper-floor point and filter key; lower-floor
  // point and key (only with a drop edge); sky flag.
  std::vector<float> rx_{}, ry_{}, rkey_{};
  std::vector<float> lx_{}, ly_{}, lkey_{};
  std::vector<std::uint8_t> sky_{};
  // The rectangles with their rotation precomputed.
  struct RectTest {
    float cx, cy, c, s, half_length, half_width;
  };
  std::vector<RectTest> rects_{};
  // Scratch for one row.
  std::vector<float> wx_{}, wy_{}, wkey_{}, val_{};
  std::vector<std::uint8_t> mode_{};
};

}  // namespace mvnav::sim
