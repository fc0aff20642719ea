#include "mvnav/pioneer/braking.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace mvnav::pioneer {

std::optional<PanicStop> panic_stop_from_string(std::string_view name) noexcept {
  if (name == "stop") return PanicStop::kStop;
  if (name == "estop") return PanicStop::kEStop;
  if (name == "auto") return PanicStop::kAuto;
  return std::nullopt;
}

void BrakingParams::validate() const {
  if (mode != PanicStop::kStop && mode != PanicStop::kEStop && mode != PanicStop::kAuto)
    throw ConfigError(fmt::format("braking: unknown panic stop mode {}", static_cast<int>(mode)));
  if (!(latency_s >= 0.0 && latency_s < 10.0))
    throw ConfigError(fmt::format("braking: latency must be in [0, 10) s, got {}", latency_s));
  if (!(decel_m_s2 > 0.0 && std::isfinite(decel_m_s2)))
    throw ConfigError(fmt::format("braking: deceleration must be a positive number of m/s^2, got {}", decel_m_s2));
  if (!(margin_m >= 0.0 && std::isfinite(margin_m)))
    throw ConfigError(fmt::format("braking: margin must be a non-negative number of metres, got {}", margin_m));
}

bool needs_emergency_stop(const BrakingParams& p, double speed_m_s, double near_view_m) noexcept {
  if (p.mode != PanicStop::kAuto) return p.mode == PanicStop::kEStop;
  const double v = std::max(0.0, speed_m_s);
  const double braking_m = v * p.latency_s + v * v / (2.0 * p.decel_m_s2);
  return braking_m > near_view_m - p.margin_m;
}

bool panic_stop(PioneerDriver& driver, const BrakingParams& p, double near_view_m) {
  const bool estop = needs_emergency_stop(p, driver.state().vel_m_s, near_view_m);
  if (estop)
    driver.emergency_stop();
  else
    driver.stop();
  return estop;
}

}  // namespace mvnav::pioneer
