#pragma once
/// @file camera_options.hpp  Camera-mounting flags shared by the tools, with units in
/// their names; settable on the command line or in the --config setup file.
#include "mvnav/camera.hpp"

#include <CLI/CLI.hpp>

#include <optional>

namespace mvnav::tools {

/// The camera setup as the tools take it: cm and degrees. Defaults: the thesis rig.
struct CameraFlags {
  double height_cm = 31.0;
  double axis_distance_cm = 100.0;
  double hfov_deg = 35.5;
  double vfov_deg = 27.0;
  double offset_cm = 34.0;
  std::optional<double> pitch_deg;  ///< replaces axis_distance_cm when set (90 = straight down)
  double roll_deg = 0.0;
  double yaw_deg = 0.0;
  double lateral_offset_cm = 0.0;

  /// SI setup for a frame of the given size (the size comes from the input).
  [[nodiscard]] CameraSetup to_setup(int width_px, int height_px) const;
};

/// Adds --height-cm, --axis-distance-cm | --pitch-deg, --hfov-deg, --vfov-deg, --offset-cm,
/// --lateral-offset-cm, --yaw-deg, --roll-deg to `app` (group "Camera setup").
void add_camera_flags(CLI::App& app, CameraFlags& flags);

}  // namespace mvnav::tools
