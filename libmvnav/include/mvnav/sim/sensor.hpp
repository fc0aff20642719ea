#pragma once
/// @file sensor.hpp  The camera's sensor: exposure time (motion blur), brightness flicker,
/// a camera-fixed glare spot, Gaussian noise, and 8-bit quantisation.
///
/// All randomness is a pure function of (seed, frame index), so any frame can be
/// produced alone and reproduced exactly.
#include "mvnav/export.hpp"
#include "mvnav/image.hpp"

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

namespace mvnav::sim {

/// A bright, camera-fixed spot (a reflection of a lamp that moves with the camera):
/// strength * exp(-r^2 / (2 radius^2)) grey levels added at distance r px from the centre.
struct MVNAV_API GlareSpot {
  double u_px = 160.0;           ///< centre column, px (pixel convention of motion_field.hpp)
  double v_px = 60.0;            ///< centre row, px
  double radius_px = 25.0;       ///< Gaussian sigma, px (> 0)
  double strength_levels = 80.0; ///< peak, grey levels (>= 0)
  void validate() const;
};

/// Sensor settings. Defaults: an ideal sensor (no noise, no flicker, no glare, no blur).
struct MVNAV_API SensorParams {
  /// Standard deviation of the additive Gaussian noise, grey levels (0..64).
  double noise_sigma_levels = 0.0;
  /// Per-frame brightness gain drawn uniformly from [1 - a, 1 + a] (mains flicker, auto
  /// exposure hunting), a in [0, 0.9].
  double flicker_amplitude = 0.0;
  std::optional<GlareSpot> glare{};
  /// Exposure time as a fraction of the frame interval, [0, 1]. The exposure is centred
  /// on the frame time, so at constant velocity the blurred image's mean pose is the
  /// truth pose. 0 = instantaneous (no motion blur).
  double exposure_fraction = 0.0;
  /// Poses averaged over the exposure when exposure_fraction > 0 (2..64).
  int blur_subframes = 6;
  /// Grey level of reflectance 1 before gain (255 = full scale).
  double white_level = 255.0;

  /// Throws ConfigError naming the field.
  void validate() const;
};

/// Applies a SensorParams to rendered reflectance images. Immutable; safe for concurrent use.
class MVNAV_API Sensor {
 public:
  /// Throws ConfigError when the parameters are invalid or the size is not positive.
  Sensor(const SensorParams& params, int width_px, int height_px, std::uint64_t seed);

  /// Brightness gain of frame `frame` (1 without flicker).
  [[nodiscard]] double gain(std::int64_t frame) const noexcept;
  /// Relative times of the exposure sub-frames within a frame, s, for a frame interval
  /// `frame_interval_s`: {0} without blur, else K times evenly spread over the centred
  /// exposure window (midpoints of K equal slices).
  [[nodiscard]] std::vector<double> exposure_offsets_s(double frame_interval_s) const;
  /// grey = gain * (white * reflectance + glare) + noise, rounded and clamped to 0..255.
  /// Precondition: reflectance has width*height values. `out` is resized.
  void expose(std::span<const float> reflectance, std::int64_t frame, GrayImage& out) const;

  [[nodiscard]] const SensorParams& params() const noexcept { return params_; }

 private:
  SensorParams params_;
  int width_ = 0;
  int height_ = 0;
  std::uint64_t seed_ = 0;
  std::vector<float> glare_{};  ///< per pixel, grey levels; empty without glare
};

}  // namespace mvnav::sim
