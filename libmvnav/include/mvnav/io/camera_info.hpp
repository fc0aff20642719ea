#pragma once
/// @file camera_info.hpp  A calibrated lens from the files calibration tools write: a ROS
/// camera_info YAML (camera_calibration, camera_calibration_parsers) or an OpenCV
/// cv::FileStorage YAML (calibrateCamera, fisheye::calibrate).
///
/// ROS camera_info: image_width, image_height, camera_matrix {rows, cols, data: [9]},
/// distortion_model (plumb_bob | equidistant), distortion_coefficients {rows, cols, data}.
/// rectification_matrix and projection_matrix describe the rectified image and are not
/// read: motion vectors come from the raw image, which K and D describe.
///
/// OpenCV: "%YAML:1.0", camera_matrix and distortion_coefficients as !!opencv-matrix
/// {rows, cols, dt, data}, image_width, image_height. OpenCV names no model: 4 or 5
/// coefficients are plumb_bob (k1 k2 p1 p2 [k3]) unless an optional key
/// `distortion_model: equidistant` (or `fisheye`) marks fisheye::calibrate's k1..k4.
///
/// Both: the principal point moves by +0.5 px into libmvnav's pixel convention
/// (camera.hpp: pixel (0,0)'s centre is (0.5, 0.5), theirs is (0, 0)). Trailing zero
/// coefficients beyond the model's count are accepted; a non-zero one (OpenCV's rational,
/// thin-prism or tilted models, ROS rational_polynomial) is refused, as is skew.
#include "mvnav/camera.hpp"
#include "mvnav/export.hpp"

#include <filesystem>
#include <string>
#include <string_view>

namespace mvnav::io {

/// A lens calibration as read from a file.
struct CameraInfo {
  int width_px = 0;   ///< frame width the lens was calibrated at, px
  int height_px = 0;  ///< frame height, px
  /// Focal lengths, principal point (libmvnav's convention) and distortion.
  CameraIntrinsics intrinsics{};
  std::string format;  ///< "ros camera_info" or "opencv"
};

/// Reads and checks a calibration file (see the file comment for the formats).
/// Throws mvnav::IoError when the file cannot be read, mvnav::FormatError naming the file
/// and the field when it does not hold a calibration libmvnav can use, and
/// mvnav::ConfigError naming the file when the distortion cannot be inverted over the
/// calibrated frame (CameraIntrinsics::validate).
[[nodiscard]] MVNAV_API CameraInfo read_camera_info(const std::filesystem::path& file);

/// As read_camera_info, from the file's text; `name_for_messages` names it in errors.
[[nodiscard]] MVNAV_API CameraInfo parse_camera_info(std::string_view text, std::string_view name_for_messages);

}  // namespace mvnav::io
