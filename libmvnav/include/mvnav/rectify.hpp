#pragma once
/// @file rectify.hpp  Vectors of a real camera (distorting lens, imperfect mount) mapped into
/// the ideal camera the analysis is written for (CameraSetup::ideal()).
#include "mvnav/camera.hpp"
#include "mvnav/export.hpp"
#include "mvnav/motion_field.hpp"

namespace mvnav {

/// Maps a motion field through the floor: each vector's measured point (block centre plus
/// texture centroid) and its reference are back-projected onto the floor with the real
/// camera's model and projected into the ideal one. Exact for floor points, so odometry and
/// the floor prediction of the precipice detector are unchanged by the mapping; a point off
/// the floor (below an edge) keeps disagreeing with the floor motion.
///
/// The output carries each vector's exact measured point as block centre (rounded) plus
/// centroid, and its motion at 1/kMotionScale px. Vectors whose ends see no floor are dropped.
/// Pure apart from its scratch field; one per stream.
class MVNAV_API FieldRectifier {
 public:
  static constexpr std::uint16_t kMotionScale = 32768;  ///< 2^15: 3e-5 px steps, exact division

  /// Throws ConfigError for an invalid setup.
  explicit FieldRectifier(const CameraSetup& real);

  /// True when the real camera is already ideal: apply() returns its input.
  [[nodiscard]] bool is_identity() const noexcept { return identity_; }
  [[nodiscard]] const CameraSetup& ideal_setup() const noexcept { return ideal_.setup(); }
  [[nodiscard]] const CameraModel& real_camera() const noexcept { return real_; }
  [[nodiscard]] const CameraModel& ideal_camera() const noexcept { return ideal_; }

  /// `out` = `in` seen by the ideal camera (frame metadata kept).
  void rectify(const MotionField& in, MotionField& out) const;
  /// The field to analyse: `in` itself for an ideal camera, else rectified into scratch
  /// (valid until the next call).
  [[nodiscard]] const MotionField& apply(const MotionField& in);

 private:
  CameraModel real_;
  CameraModel ideal_;
  bool identity_ = true;
  MotionField scratch_{};
};

}  // namespace mvnav
