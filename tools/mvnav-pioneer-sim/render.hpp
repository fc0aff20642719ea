#pragma once
/// @file render.hpp  mvnav-pioneer-sim --render-to: the camera of the closed loop. In real
/// time at --fps, renders what the thesis camera sees of the floor from the SimRobot's TRUE
/// pose (mvnav::sim::FloorRenderer + Sensor) and writes raw gray8 frames (WxH bytes each,
/// no header) to a FIFO or a file; keeps a per-frame truth record and, on exit, writes the
/// truth CSV (complete files only: .part then rename) and a one-line summary.
#include "camera_options.hpp"

#include "mvnav/image.hpp"
#include "mvnav/pioneer/sim_robot.hpp"
#include "mvnav/pose2.hpp"
#include "mvnav/sim/renderer.hpp"
#include "mvnav/sim/sensor.hpp"

#include <CLI/CLI.hpp>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace mvnav::tools {

/// The render-mode flags; names and meanings as in mvnav-sim.
struct RenderFlags {
  std::string render_to;     ///< FIFO or file; empty = no rendering
  std::string truth;         ///< truth CSV written on exit
  std::string size = "320x240";
  double fps = 10.0;
  CameraFlags camera;
  std::string surface = "carpet";
  std::string texture;
  double texel_cm = 0.3;
  std::optional<double> edge_distance_cm;
  double edge_angle_deg = 0.0;
  std::string edge_kind = "drop";
  double edge_drop_cm = 20.0;
  double edge_lower_gain = 1.0;
  double noise_sigma = 0.0;
  std::uint64_t seed = 1;
  /// --camera-stall AT_S,FOR_S: no frame from AT_S after the first delivered one, for
  /// FOR_S (the FIFO stays open): a camera that stalls. Empty = none.
  std::vector<double> camera_stall;
};

/// Adds --render-to, --truth, --size, --fps, the camera setup flags, --surface, --texture,
/// --texel-cm, --edge-*, --noise-sigma, --seed and --camera-stall (groups "Camera (--render-to)"
/// and "Floor").
void add_render_flags(CLI::App& app, RenderFlags& flags);

/// The real-time camera. Not thread-safe.
class RobotCamera {
 public:
  /// Validates the flags (ConfigError naming the flag), builds the floor and the renderer,
  /// and checks the output paths (IoError/OutputError naming them). The FIFO is opened
  /// lazily: frames due before a reader opened it are counted as not delivered.
  /// `start_pose`: the robot's start pose; the floor and edge are fixed relative to it.
  RobotCamera(const RenderFlags& flags, const Pose2& start_pose);
  ~RobotCamera();
  RobotCamera(const RobotCamera&) = delete;
  RobotCamera& operator=(const RobotCamera&) = delete;

  /// Time of the next frame on the robot clock, s.
  [[nodiscard]] double next_frame_s() const noexcept;
  /// Call often (every loop turn, after the robot was advanced to now): tracks the edge
  /// crossing, captures a frame when one is due, and pushes pending bytes to the output
  /// without blocking.
  void service(const pioneer::SimRobot& robot);
  /// Writes the truth CSV and returns the summary line (no line end).
  std::string finish(const pioneer::SimRobot& robot);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mvnav::tools
