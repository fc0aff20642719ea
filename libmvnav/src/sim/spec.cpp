#include "mvnav/sim/spec.hpp"

#include "mvnav/camera.hpp"
#include "mvnav/error.hpp"
#include "mvnav/text.hpp"

#include <fmt/format.h>

#include <cmath>

namespace mvnav::sim {

std::vector<double> parse_number_fields(std::string_view label, const std::string& text,
                                        const std::vector<std::string>& names, std::size_t required) {
  const std::vector<std::string> parts = split_commas(text);
  std::string expected;
  for (std::size_t i = 0; i < names.size(); ++i)
    expected += (i ? "," : "") + (i < required ? names[i] : "[" + names[i] + "]");
  if (parts.size() < required || parts.size() > names.size())
    throw ConfigError(fmt::format("{} '{}': expected {} ({} comma-separated number{}), got {} field{}", label, text,
                                  expected, required == names.size() ? fmt::format("{}", required)
                                                                     : fmt::format("{} to {}", required, names.size()),
                                  names.size() == 1 ? "" : "s", parts.size(), parts.size() == 1 ? "" : "s"));
  std::vector<double> v;
  for (std::size_t i = 0; i < parts.size(); ++i)
    v.push_back(
        parse_number(parts[i], fmt::format("{} '{}': {} (field {} of {})", label, text, names[i], i + 1, expected)));
  return v;
}

Segment parse_segment(const std::string& text, std::string_view label) {
  const auto v = parse_number_fields(label, text, {"V_CM_S", "W_DEG_S", "SECONDS"}, 3);
  if (!(v[2] > 0.0))
    throw ConfigError(fmt::format("{} '{}': SECONDS must be a positive duration, got {}", label, text, v[2]));
  if (std::abs(v[0]) > 1000.0)
    throw ConfigError(fmt::format("{} '{}': V_CM_S must be within +-1000 cm/s, got {}", label, text, v[0]));
  if (std::abs(v[1]) > 3600.0)
    throw ConfigError(fmt::format("{} '{}': W_DEG_S must be within +-3600 deg/s, got {}", label, text, v[1]));
  return {v[0] / 100.0, deg_to_rad(v[1]), v[2]};
}

FloorRect parse_rect(const std::string& text, std::string_view label) {
  const auto v = parse_number_fields(label, text, {"X_CM", "Y_CM", "LENGTH_CM", "WIDTH_CM", "ANGLE_DEG", "GREY"}, 4);
  if (!(v[2] > 0.0 && v[3] > 0.0))
    throw ConfigError(fmt::format("{} '{}': LENGTH_CM and WIDTH_CM must be positive", label, text));
  FloorRect r;
  r.center_x_m = v[0] / 100.0;
  r.center_y_m = v[1] / 100.0;
  r.length_m = v[2] / 100.0;
  r.width_m = v[3] / 100.0;
  if (v.size() > 4) r.angle_rad = deg_to_rad(v[4]);
  if (v.size() > 5) {
    if (!(v[5] >= 0.0 && v[5] <= 255.0))
      throw ConfigError(fmt::format("{} '{}': GREY must be a grey level 0..255, got {}", label, text, v[5]));
    r.reflectance = static_cast<float>(v[5] / 255.0);
  }
  return r;
}

GlareSpot parse_glare(const std::string& text, std::string_view label) {
  const auto v = parse_number_fields(label, text, {"U_PX", "V_PX", "RADIUS_PX", "STRENGTH"}, 4);
  if (!(v[2] > 0.0))
    throw ConfigError(fmt::format("{} '{}': RADIUS_PX must be positive, got {}", label, text, v[2]));
  if (!(v[3] >= 0.0 && v[3] <= 1000.0))
    throw ConfigError(fmt::format("{} '{}': STRENGTH must be 0..1000 grey levels, got {}", label, text, v[3]));
  return {v[0], v[1], v[2], v[3]};
}

}  // namespace mvnav::sim
