#pragma once
/// @file robot_camera.hpp  The camera of a closed loop in simulation: frames of the floor
/// as a camera on a simulated robot sees it from the robot's TRUE pose (FloorRenderer +
/// Sensor), due at a fixed rate on the robot's clock, with a per-frame truth record (pose,
/// distance to the edge, commanded and true speed, delivered or not). A frame due while the
/// previous one is still being delivered is counted as not delivered; a loop that fell
/// behind by more than a frame skips the missed slots, as a camera would. A stall fault
/// withholds frames for a while after the first delivered one.
///
/// Pure: no I/O, no clock (times come in with the samples). Not thread-safe.
#include "mvnav/export.hpp"
#include "mvnav/image.hpp"
#include "mvnav/pose2.hpp"
#include "mvnav/sim/renderer.hpp"
#include "mvnav/sim/sensor.hpp"
#include "mvnav/sim/surface.hpp"

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace mvnav::sim {

struct MVNAV_API RobotCameraParams {
  SceneParams scene{};   ///< the camera (with the frame size) and the edge, in the start frame
  SensorParams sensor{};
  double frame_rate_hz = 10.0;  ///< (0, 100]
  std::uint64_t seed = 1;       ///< sensor noise
  /// Stall fault: no frame from `stall_at_s` after the first delivered one, for
  /// `stall_for_s` (0 = no stall).
  double stall_at_s = 0.0;
  double stall_for_s = 0.0;
  /// Throws ConfigError naming the field.
  void validate() const;
};

/// The robot as the camera samples it.
struct RobotSample {
  double time_s = 0.0;             ///< robot clock
  Pose2 true_pose{};               ///< rotation centre, in the robot's world frame
  double commanded_vel_m_s = 0.0;  ///< forward velocity set point
  double true_vel_m_s = 0.0;
};

/// One frame slot's truth.
struct CameraTruth {
  std::int64_t frame = 0;
  double time_s = 0.0;
  Pose2 pose{};        ///< rotation centre relative to the start pose
  double edge_m = 0.0; ///< camera foot point to the edge, + = ahead (NaN without an edge)
  double commanded_vel_m_s = 0.0;
  double true_vel_m_s = 0.0;
  bool delivered = false;
};

struct RobotCameraStats {
  std::int64_t delivered = 0;
  std::int64_t undelivered = 0;  ///< slots skipped, stalled or not taken by the output
  std::int64_t withheld = 0;     ///< of those, by the stall fault
  bool crossed = false;          ///< the camera's foot point went beyond the edge
};

class MVNAV_API RobotCamera {
 public:
  /// `start_pose`: the robot's start pose; floor and edge are fixed relative to it.
  /// Throws ConfigError for invalid params or a null floor.
  RobotCamera(const RobotCameraParams& params, std::shared_ptr<const Surface> floor, const Pose2& start_pose);

  /// Time of the next frame on the robot clock, s.
  [[nodiscard]] double next_frame_s() const noexcept;
  /// Call often (every loop turn): tracks the edge crossing and, when a frame is due,
  /// captures it. Returns the frame to deliver now (valid until the next call), or nullptr:
  /// none due, withheld, or `can_deliver` false (the output still busy with the last one).
  const GrayImage* capture(const RobotSample& sample, bool can_deliver);

  /// The pose relative to the start pose.
  [[nodiscard]] Pose2 local(const Pose2& true_pose) const { return compose(start_inverse_, true_pose); }
  /// Camera foot point to the edge from a local pose, + = ahead, m; NaN without an edge.
  [[nodiscard]] double edge_distance_m(const Pose2& local_pose) const;
  [[nodiscard]] bool has_edge() const noexcept { return params_.scene.edge.has_value(); }
  [[nodiscard]] const std::vector<CameraTruth>& truth() const noexcept { return rows_; }
  [[nodiscard]] const RobotCameraStats& stats() const noexcept { return stats_; }
  [[nodiscard]] const RobotCameraParams& params() const noexcept { return params_; }

 private:
  [[nodiscard]] bool stalled(double time_s) const noexcept;
  RobotCameraParams params_;
  Pose2 start_inverse_;
  FloorRenderer renderer_;
  Sensor sensor_;
  std::int64_t next_frame_ = 0;
  std::optional<double> first_delivery_s_;  // robot time of the first delivered frame
  std::vector<float> reflectance_;
  GrayImage image_;
  std::vector<CameraTruth> rows_;
  RobotCameraStats stats_;
};

/// The camera's truth CSV (mvnav-pioneer-sim --truth): the header, no line end.
[[nodiscard]] MVNAV_API const char* camera_truth_csv_header() noexcept;
/// One row, no line end: cm and degrees relative to the start pose (3 and 4 decimals), the
/// edge distance in cm (empty without an edge), the speeds in cm/s, delivered as 0/1.
[[nodiscard]] MVNAV_API std::string format_camera_truth_row(const CameraTruth& row);

}  // namespace mvnav::sim
