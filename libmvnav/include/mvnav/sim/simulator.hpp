#pragma once
/// @file simulator.hpp  The floor simulator: a trajectory, a scene and a sensor turned into
/// frames plus exact ground truth (thesis setup by default: 320x240 at 10 fps, the camera
/// of camera.hpp).
///
/// Frame i is taken at t = i / frame_rate. Its truth is the pose of the rotation centre in
/// the start frame at that time (yaw continuous, not wrapped) and, when the scene has an
/// edge, the signed perpendicular distance from the camera's foot point to the edge line
/// (positive while the edge is ahead).
#include "mvnav/export.hpp"
#include "mvnav/sim/renderer.hpp"
#include "mvnav/sim/sensor.hpp"
#include "mvnav/sim/trajectory.hpp"

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

namespace mvnav::sim {

/// All simulator settings except the trajectory and the surface.
struct MVNAV_API SimParams {
  SceneParams scene{};
  SensorParams sensor{};
  double frame_rate_hz = 10.0;  ///< (0, 1000]
  std::uint64_t seed = 1;       ///< drives the sensor noise and flicker
  /// Throws ConfigError naming the field.
  void validate() const;
};

/// Ground truth of one frame.
struct FrameTruth {
  std::int64_t frame = 0;
  double time_s = 0.0;
  Pose2 pose{};                               ///< rotation centre, start frame; yaw continuous
  Segment velocity{};                          ///< commanded (v, w) at time_s (duration unused)
  std::optional<double> edge_distance_m{};    ///< camera foot point to the edge line, m (+ = ahead)
};

/// Produces frames on demand. Not thread-safe (owns a renderer with scratch buffers).
class MVNAV_API Simulator {
 public:
  /// Throws ConfigError when the parameters are invalid or the surface is null.
  Simulator(const SimParams& params, Trajectory trajectory, std::shared_ptr<const Surface> surface);

  /// Frames covering the trajectory, start and end included (Trajectory::frame_count).
  [[nodiscard]] std::int64_t frame_count() const noexcept { return frame_count_; }
  /// Time of a frame, s: frame / frame rate.
  [[nodiscard]] double frame_time_s(std::int64_t frame) const noexcept;
  /// Exact ground truth of a frame.
  [[nodiscard]] FrameTruth truth(std::int64_t frame) const noexcept;
  /// Renders frame `frame` (any order; deterministic) into `out` (resized to the camera size).
  void render(std::int64_t frame, GrayImage& out);
  /// The same frame before the sensor: reflectance in [0, 1], motion blur included.
  void render_reflectance(std::int64_t frame, std::vector<float>& out);

  [[nodiscard]] const SimParams& params() const noexcept { return params_; }
  [[nodiscard]] const Trajectory& trajectory() const noexcept { return trajectory_; }
  [[nodiscard]] FloorRenderer& renderer() noexcept { return renderer_; }
  [[nodiscard]] const Sensor& sensor() const noexcept { return sensor_; }

 private:
  SimParams params_;
  Trajectory trajectory_;
  FloorRenderer renderer_;
  Sensor sensor_;
  std::int64_t frame_count_ = 0;
  std::vector<double> exposure_offsets_s_{};
  std::vector<Pose2> poses_{};
  std::vector<float> reflectance_{};
};

/// The truth CSV header: "frame,time_s,x_cm,y_cm,yaw_deg" plus ",edge_dist_cm" when
/// `with_edge` (no line end).
[[nodiscard]] MVNAV_API std::string truth_csv_header(bool with_edge);
/// One truth CSV row (no line end): centimetres and degrees with 6 decimals, time with 6.
/// The edge column is written when `with_edge` (empty if the row has no edge distance).
[[nodiscard]] MVNAV_API std::string format_truth_row(const FrameTruth& truth, bool with_edge);

}  // namespace mvnav::sim
