#pragma once
/// @file calibration_drive.hpp  One drive's fields as the mount calibration
/// (mount_calibration.hpp) reads them: one displayed frame of motion per vector, measured on
/// the decoded pictures (vector_refine.hpp) and with texture centroids, as the default odometry
/// path prepares them; the planar odometry's last step seeds the next frame's measurement.
/// Pure: the caller decodes. Not thread-safe.
#include "mvnav/camera.hpp"
#include "mvnav/export.hpp"
#include "mvnav/image.hpp"
#include "mvnav/motion_field.hpp"
#include "mvnav/planar.hpp"
#include "mvnav/vector_refine.hpp"

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace mvnav {

class MVNAV_API CalibrationDrive {
 public:
  /// `camera` makes the camera from the first frame's size; `seed`, when of that size,
  /// replaces it as the camera whose predictions seed the measurement (e.g. a turn measured
  /// with the straight drive's mount: a good guess matters for a turn's large motions).
  /// `source` names the drive in messages.
  CalibrationDrive(std::function<CameraSetup(int width_px, int height_px)> camera, const RefineParams& refine,
                   std::string source, std::optional<CameraSetup> seed = std::nullopt);

  /// The next decoded frame and its luma (nullptr without pictures, e.g. a log). Throws
  /// FormatError naming the source when the frame size changes.
  void push(const MotionField& raw, const GrayImage* picture);

  /// The prepared fields, in order. Throws FormatError naming the source when there are none.
  [[nodiscard]] const std::vector<MotionField>& fields() const;
  /// Valid once a frame was pushed: the camera the fields were measured with.
  [[nodiscard]] const CameraSetup& setup() const { return *setup_; }

 private:
  std::function<CameraSetup(int, int)> camera_;
  RefineParams refine_;
  std::string source_;
  std::optional<CameraSetup> seed_;
  MotionNormaliser normaliser_;
  std::optional<CameraSetup> setup_;
  std::optional<PlanarOdometry> odometry_;  // its last step seeds the measurement of the next
  MotionField field_;
  std::vector<MotionField> fields_;
};

}  // namespace mvnav
