// Precipice detection as a new user meets it (issue 18): simulated runs through the encoder,
// the planar odometry and PrecipiceParams::planar(), with no commanded motion
// (tests/support/cliff_scenario.hpp). Truth: the simulator's camera-to-edge distance.
#include "catch.hpp"
#include "cliff_scenario.hpp"

#include <fmt/format.h>

#include <cmath>
#include <numbers>

using mvnav::DangerReason;
using mvnav::testing::Beyond;
using mvnav::testing::CliffScenario;
using mvnav::testing::run_cliff_scenario;

namespace {

CliffScenario approach(Beyond b, double v_cm_s, double radius_m, std::uint64_t seed) {
  CliffScenario sc;
  sc.beyond = b;
  sc.v_m_s = v_cm_s / 100.0;
  sc.w_rad_s = radius_m == 0.0 ? 0.0 : sc.v_m_s / radius_m;
  sc.seed = seed;
  return sc;
}

std::string describe(const mvnav::testing::CliffResult& r) {
  return fmt::format("{} frames, {} judged, PANIC {} at {:.1f} cm ({}), {} PANIC frames", r.frames, r.judged_frames,
                     r.panicked, r.panic_edge_m * 100.0, mvnav::to_string(r.reason), r.panic_frames);
}

}  // namespace

TEST_CASE("cliff sim: arc approaches to a stairwell and an 18 cm step PANIC at least 15 cm before the edge",
          "[sim][precipice]") {
  for (const auto& [b, v, radius] : {std::tuple{Beyond::kStairwell, 25.0, 2.5}, std::tuple{Beyond::kStairwell, 25.0, -2.5},
                                     std::tuple{Beyond::kStep18, 15.0, 2.0}, std::tuple{Beyond::kStep18, 15.0, -1.5}}) {
    const auto r = run_cliff_scenario(approach(b, v, radius, 7));
    INFO(mvnav::testing::to_string(b) << " at " << v << " cm/s, radius " << radius << " m: " << describe(r));
    REQUIRE(r.panicked);
    CHECK(r.panic_edge_m >= 0.15);
    CHECK(r.panic_edge_m <= 1.2);  // raised by the edge, not at the start
  }
}

TEST_CASE("cliff sim: white paper ahead, straight and on an arc, PANICs at least 15 cm before the edge",
          "[sim][precipice]") {
  for (const double radius : {0.0, 2.0}) {
    const auto r = run_cliff_scenario(approach(Beyond::kPaper, 15.0, radius, 11));
    INFO("radius " << radius << " m: " << describe(r));
    REQUIRE(r.panicked);
    CHECK(r.panic_edge_m >= 0.15);
    CHECK(r.panic_edge_m <= 1.2);
  }
}

TEST_CASE("cliff sim: edge-free arcs and a normal stop raise no PANIC, and the moving frames are judged",
          "[sim][precipice]") {
  SECTION("arcs of radius 1 m and 2 m, both ways, at 25 cm/s") {
    for (const double radius : {1.0, -2.0}) {
      CliffScenario sc;
      sc.segments = {{0.25, 0.25 / radius, 3.0}};
      sc.seed = 21;
      const auto r = run_cliff_scenario(sc);
      INFO("radius " << radius << " m: " << describe(r));
      CHECK_FALSE(r.panicked);
      CHECK(r.judged_frames >= 30);  // 3 s at 10 fps, plus the start
    }
  }
  SECTION("30 cm/s to rest at 300 mm/s^2, straight and on a 2 m arc") {
    for (const double w : {0.0, 0.15}) {
      CliffScenario sc;
      sc.segments = mvnav::testing::stop_segments(0.30, w, 1.5, 0.3, 1.0);
      sc.seed = 23;
      const auto r = run_cliff_scenario(sc);
      INFO("w " << w << " rad/s: " << describe(r));
      CHECK_FALSE(r.panicked);
      CHECK(r.judged_frames >= 20);
    }
  }
  SECTION("a turn in place is reported but not judged") {
    CliffScenario sc;
    sc.segments = {{0.0, 30.0 * std::numbers::pi / 180.0, 2.0}};
    sc.seed = 25;
    const auto r = run_cliff_scenario(sc);
    INFO(describe(r));
    CHECK_FALSE(r.panicked);
    CHECK(r.judged_frames <= 2);
  }
}
