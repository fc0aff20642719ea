#pragma once
/// @file braking.hpp  How a robot stops on PANIC: STOP (decelerate within its limits) or
/// E_STOP (at once), chosen by whether a gentle stop ends before the edge can be reached.
#include "mvnav/export.hpp"
#include "mvnav/pioneer/driver.hpp"

#include <cstdint>
#include <optional>
#include <string_view>

namespace mvnav::pioneer {

enum class PanicStop : std::uint8_t {
  kStop,   ///< STOP: decelerate within the robot's TransDecel
  kEStop,  ///< E_STOP: at once, ignoring the limits
  /// STOP when its braking distance from the speed the last SIP reported,
  /// v x latency_s + v^2 / (2 x decel), fits within the camera's nearest view (the floor
  /// distance of the bottom image row from the camera's foot point) less margin_m; else
  /// E_STOP. PANIC comes when the edge reaches the bottom of the image, so a gentle stop that
  /// needs more than that cannot be safe.
  kAuto,
};

/// "stop", "estop" or "auto"; nullopt for anything else.
[[nodiscard]] MVNAV_API std::optional<PanicStop> panic_stop_from_string(std::string_view name) noexcept;

struct MVNAV_API BrakingParams {
  PanicStop mode = PanicStop::kAuto;
  double latency_s = 0.15;     ///< capture to command, s (>= 0)
  double decel_m_s2 = 0.3;     ///< the robot's STOP deceleration, m/s^2 (> 0; P2OS default 300 mm/s^2)
  double margin_m = 0.10;      ///< what must be left of the nearest view, m (>= 0)
  /// Throws ConfigError naming the field.
  void validate() const;
};

/// True when the rule asks for E_STOP at forward speed `speed_m_s` (negative counts as 0).
[[nodiscard]] MVNAV_API bool needs_emergency_stop(const BrakingParams& p, double speed_m_s, double near_view_m) noexcept;

/// Sends STOP or E_STOP by the rule from the driver's last reported speed; true for E_STOP.
MVNAV_API bool panic_stop(PioneerDriver& driver, const BrakingParams& p, double near_view_m);

}  // namespace mvnav::pioneer
