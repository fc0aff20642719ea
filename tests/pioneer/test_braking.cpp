// The PANIC braking rule: STOP when a gentle stop ends short of the nearest view, else E_STOP.
#include "catch.hpp"

#include "mvnav/error.hpp"
#include "mvnav/pioneer/braking.hpp"

using mvnav::pioneer::BrakingParams;
using mvnav::pioneer::needs_emergency_stop;
using mvnav::pioneer::PanicStop;

TEST_CASE("braking: auto chooses E_STOP exactly when STOP would not end short of the view", "[pioneer][braking]") {
  BrakingParams p;  // 150 ms, 0.3 m/s^2, 10 cm margin
  const double near_view_m = 0.52;  // the thesis rig's bottom image row
  // v 0.25 + v^2 / 0.6 <= 0.42 at v = 0.4 m/s: 0.06 + 0.2667 = 0.327 -> STOP.
  CHECK_FALSE(needs_emergency_stop(p, 0.40, near_view_m));
  // v = 0.5 m/s: 0.075 + 0.4167 = 0.4917 > 0.42 -> E_STOP.
  CHECK(needs_emergency_stop(p, 0.50, near_view_m));
  // The boundary: 0.15 v + v^2 / 0.6 = 0.42 at v = 0.45901 m/s.
  CHECK_FALSE(needs_emergency_stop(p, 0.4589, near_view_m));
  CHECK(needs_emergency_stop(p, 0.4592, near_view_m));
  CHECK_FALSE(needs_emergency_stop(p, -1.0, near_view_m));  // reversing: no braking distance ahead
  p.mode = PanicStop::kStop;
  CHECK_FALSE(needs_emergency_stop(p, 2.0, near_view_m));
  p.mode = PanicStop::kEStop;
  CHECK(needs_emergency_stop(p, 0.0, near_view_m));
}

TEST_CASE("braking: parameters are validated", "[pioneer][braking]") {
  BrakingParams p;
  CHECK_NOTHROW(p.validate());
  p.decel_m_s2 = 0.0;
  CHECK_THROWS_WITH(p.validate(), Catch::Contains("deceleration"));
  p = {};
  p.latency_s = -1.0;
  CHECK_THROWS_WITH(p.validate(), Catch::Contains("latency"));
  p = {};
  p.margin_m = -0.1;
  CHECK_THROWS_WITH(p.validate(), Catch::Contains("margin"));
}

TEST_CASE("braking: the stop modes by name", "[pioneer][braking]") {
  CHECK(mvnav::pioneer::panic_stop_from_string("stop") == mvnav::pioneer::PanicStop::kStop);
  CHECK(mvnav::pioneer::panic_stop_from_string("estop") == mvnav::pioneer::PanicStop::kEStop);
  CHECK(mvnav::pioneer::panic_stop_from_string("auto") == mvnav::pioneer::PanicStop::kAuto);
  CHECK_FALSE(mvnav::pioneer::panic_stop_from_string("E_STOP").has_value());
}
