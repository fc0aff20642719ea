#pragma once
/// @file render.hpp  mvnav-pioneer-sim --render-to: the camera of the closed loop. In real
/// time at --fps, what the thesis camera sees of the floor from the SimRobot's TRUE pose
/// (mvnav/sim/camera_stream.hpp), as raw gray8 frames (WxH bytes each, no header) to a FIFO
/// or a file; on exit, the truth CSV (complete files only: .part then rename) and a
/// one-line summary.
#include "camera_options.hpp"

#include "mvnav/pose2.hpp"
#include "mvnav/sim/camera_stream.hpp"
#include "mvnav/sim/renderer.hpp"

#include <CLI/CLI.hpp>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace mvnav::tools {

/// The floor edge flags (--edge-*; as mvnav-sim's).
struct EdgeFlags {
  std::optional<double> distance_cm;  ///< none: no edge
  double angle_deg = 0.0;
  std::string kind = "drop";
  double drop_cm = 20.0;
  double lower_gain = 1.0;
  /// The edge they describe; throws ConfigError naming the flag.
  [[nodiscard]] sim::FloorEdge to_edge() const;
};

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
  EdgeFlags edge;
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

/// The closed loop's camera from the flags: the library's sim::CameraStream, its frames
/// written to --render-to without blocking. Validates the flags (ConfigError naming the
/// flag), checks the output paths (IoError, OutputError naming them), builds the floor and
/// opens the output when it can: a FIFO once a reader has it. `start_pose`: the robot's;
/// the floor and edge are fixed to it.
[[nodiscard]] std::unique_ptr<sim::CameraStream> make_camera(const RenderFlags& flags, const Pose2& start_pose);

/// The last frame, then the --truth CSV; returns the summary line (no line end).
std::string finish_camera(sim::CameraStream& camera, const RenderFlags& flags, const sim::RobotSample& now);

}  // namespace mvnav::tools
