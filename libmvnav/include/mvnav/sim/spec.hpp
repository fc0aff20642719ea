#pragma once
/// @file spec.hpp  A simulated run's pieces written as text, in the units a person types
/// (cm, degrees, grey levels): a path segment "V_CM_S,W_DEG_S,SECONDS", a textureless floor
/// rectangle and a glare spot. Every error is a ConfigError that starts with `label` (what
/// the caller calls the value, e.g. its flag) and the text, and names the field. Pure.
#include "mvnav/export.hpp"
#include "mvnav/sim/renderer.hpp"
#include "mvnav/sim/sensor.hpp"
#include "mvnav/sim/trajectory.hpp"

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace mvnav::sim {

/// The comma-separated numbers of `text`, named `names` in order, of which the first
/// `required` must be there and the rest may be. Throws ConfigError for a wrong count
/// ("expected A,B,[C] (2 to 3 comma-separated numbers), got 4 fields") or a field that is
/// not a finite number (naming it and its position).
[[nodiscard]] MVNAV_API std::vector<double> parse_number_fields(std::string_view label, const std::string& text,
                                                                const std::vector<std::string>& names,
                                                                std::size_t required);

/// "V_CM_S,W_DEG_S,SECONDS": forward cm/s (|v| <= 1000), turn deg/s counter-clockwise
/// (|w| <= 3600) for SECONDS > 0, as the Segment in m/s and rad/s.
[[nodiscard]] MVNAV_API Segment parse_segment(const std::string& text, std::string_view label);

/// "X_CM,Y_CM,LENGTH_CM,WIDTH_CM[,ANGLE_DEG[,GREY]]": centre, positive sides, the length's
/// direction from the start heading (default 0) and a grey level 0..255 (default: the
/// FloorRect's reflectance).
[[nodiscard]] MVNAV_API FloorRect parse_rect(const std::string& text, std::string_view label);

/// "U_PX,V_PX,RADIUS_PX,STRENGTH": centre pixel, sigma > 0, peak 0..1000 grey levels.
[[nodiscard]] MVNAV_API GlareSpot parse_glare(const std::string& text, std::string_view label);

}  // namespace mvnav::sim
