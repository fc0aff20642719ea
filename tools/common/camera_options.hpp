#pragma once
/// @file camera_options.hpp  Camera-mounting flags shared by the tools, with units in
/// their names; settable on the command line or in the --config setup file.
#include "mvnav/camera.hpp"
#include "mvnav/io/camera_info.hpp"
#include "mvnav/odometry_run.hpp"

#include <CLI/CLI.hpp>

#include <optional>
#include <string>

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
  /// A ROS camera_info or OpenCV calibration YAML (mvnav/io/camera_info.hpp); when set, its
  /// lens replaces hfov_deg and vfov_deg, and the video must have its frame size.
  std::string camera_info;

  /// SI setup for a frame of the given size (the size comes from the input). Throws
  /// ConfigError naming the flag; with camera_info, also for a frame size other than the
  /// calibrated one, and the reader's errors (prefixed with --camera-info).
  [[nodiscard]] CameraSetup to_setup(int width_px, int height_px) const;
  /// to_setup() of a copy of these flags, for the library's runs (mvnav::CameraForSize).
  [[nodiscard]] CameraForSize for_size() const;
  /// Checks the flags and reads camera_info before the input's size is known: the setup of
  /// a 320x240 frame, or of the calibrated size with camera_info. Throws as to_setup.
  void validate() const;
  /// The calibration camera_info names, read once (later calls return the cached one);
  /// nullptr without camera_info. Not thread-safe.
  [[nodiscard]] const io::CameraInfo* lens() const;

 private:
  /// The flags as SI for a frame of the given size; `info`'s lens replaces the view angles.
  [[nodiscard]] CameraSetup setup_for(int width_px, int height_px, const io::CameraInfo* info) const;
  mutable std::optional<io::CameraInfo> lens_{};  ///< camera_info as read (lens())
};

/// Adds --height-cm, --axis-distance-cm | --pitch-deg, --hfov-deg, --vfov-deg, --offset-cm,
/// --lateral-offset-cm, --yaw-deg, --roll-deg and --camera-info (which excludes the view
/// angles) to `app` (group "Camera setup").
void add_camera_flags(CLI::App& app, CameraFlags& flags);

}  // namespace mvnav::tools
