#include "mvnav/sim/sensor.hpp"

#include "random.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace mvnav::sim {

namespace {
constexpr std::uint64_t kStreamFlicker = 0xF11C;
constexpr std::uint64_t kStreamNoise = 0x9015E;
}  // namespace

void GlareSpot::validate() const {
  if (!std::isfinite(u_px) || !std::isfinite(v_px)) throw ConfigError("glare spot: centre must be finite");
  if (!(radius_px > 0.0) || !std::isfinite(radius_px))
    throw ConfigError(fmt::format("glare spot: radius must be a positive number of pixels, got {}", radius_px));
  if (!(strength_levels >= 0.0 && strength_levels <= 1000.0))
    throw ConfigError(fmt::format("glare spot: strength must be 0..1000 grey levels, got {}", strength_levels));
}

void SensorParams::validate() const {
  if (!(noise_sigma_levels >= 0.0 && noise_sigma_levels <= 64.0))
    throw ConfigError(fmt::format("sensor: noise sigma must be 0..64 grey levels, got {}", noise_sigma_levels));
  if (!(flicker_amplitude >= 0.0 && flicker_amplitude <= 0.9))
    throw ConfigError(fmt::format("sensor: flicker amplitude must be 0..0.9, got {}", flicker_amplitude));
  if (glare) glare->validate();
  if (!(exposure_fraction >= 0.0 && exposure_fraction <= 1.0))
    throw ConfigError(fmt::format("sensor: exposure fraction must be 0..1, got {}", exposure_fraction));
  if (blur_subframes < 2 || blur_subframes > 64)
    throw ConfigError(fmt::format("sensor: blur sub-frames must be 2..64, got {}", blur_subframes));
  if (!(white_level > 0.0 && white_level <= 1000.0))
    throw ConfigError(fmt::format("sensor: white level must be in (0, 1000], got {}", white_level));
}

Sensor::Sensor(const SensorParams& params, int width_px, int height_px, std::uint64_t seed)
    : params_(params), width_(width_px), height_(height_px), seed_(seed) {
  params_.validate();
  if (width_px <= 0 || height_px <= 0)
    throw ConfigError(fmt::format("sensor: size must be positive, got {}x{}", width_px, height_px));
  if (params_.glare && params_.glare->strength_levels > 0.0) {
    const GlareSpot& g = *params_.glare;
    glare_.resize(static_cast<std::size_t>(width_px) * static_cast<std::size_t>(height_px));
    const double k = -0.5 / (g.radius_px * g.radius_px);
    for (int v = 0; v < height_px; ++v)
      for (int u = 0; u < width_px; ++u) {
        const double du = u + 0.5 - g.u_px;
        const double dv = v + 0.5 - g.v_px;
        glare_[static_cast<std::size_t>(v) * static_cast<std::size_t>(width_px) + static_cast<std::size_t>(u)] =
            static_cast<float>(g.strength_levels * std::exp(k * (du * du + dv * dv)));
      }
  }
}

double Sensor::gain(std::int64_t frame) const noexcept {
  if (params_.flicker_amplitude <= 0.0) return 1.0;
  const double u = detail::to_unit(detail::hash(seed_, kStreamFlicker, static_cast<std::uint64_t>(frame)));
  return 1.0 + params_.flicker_amplitude * (2.0 * u - 1.0);
}

std::vector<double> Sensor::exposure_offsets_s(double frame_interval_s) const {
  if (params_.exposure_fraction <= 0.0) return {0.0};
  const int k = params_.blur_subframes;
  const double window = params_.exposure_fraction * frame_interval_s;
  std::vector<double> t(static_cast<std::size_t>(k));
  for (int i = 0; i < k; ++i) t[static_cast<std::size_t>(i)] = window * ((i + 0.5) / k - 0.5);
  return t;
}

void Sensor::expose(std::span<const float> reflectance, std::int64_t frame, GrayImage& out) const {
  const std::size_t n = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
  if (out.width_px != width_ || out.height_px != height_ || out.pixels.size() != n) out = GrayImage(width_, height_);
  const float g = static_cast<float>(gain(frame));
  const float white = static_cast<float>(params_.white_level) * g;
  const bool glare = !glare_.empty();
  const bool noisy = params_.noise_sigma_levels > 0.0;
  detail::Rng rng(detail::hash(seed_, kStreamNoise, static_cast<std::uint64_t>(frame)));
  const float sigma = static_cast<float>(params_.noise_sigma_levels);
  double n0 = 0.0, n1 = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    float v = white * reflectance[k];
    if (glare) v += g * glare_[k];
    if (noisy) {
      if ((k & 1U) == 0) rng.normal_pair(n0, n1);
      v += sigma * static_cast<float>((k & 1U) == 0 ? n0 : n1);
    }
    out.pixels[k] = static_cast<std::uint8_t>(std::clamp(v + 0.5f, 0.0f, 255.0f));
  }
}

}  // namespace mvnav::sim
