// The closed loop in simulation (tests/support/closed_loop.hpp): a simulated Pioneer 2AT
// driven over the full serial protocol toward a stairwell edge, every frame rendered from
// its true pose, encoded, run through the odometry and the precipice detector; on PANIC the
// controller sends STOP through the driver and the robot brakes at 300 mm/s^2.
// Truth is the simulation's: the robot's true pose against the edge line.
// Checked point: the camera's foot point (what the thesis reported) AND the nearer front
// corner of the body (p2at.p RobotLengthFront 313 mm) must both stay before the edge.
#include "catch.hpp"

#include "closed_loop.hpp"

#include "mvnav/av/ffmpeg_log.hpp"
#include "mvnav/error.hpp"

#include <fmt/format.h>

#include <cmath>
#include <tuple>

using mvnav::loop::ClosedLoopConfig;
using mvnav::loop::ClosedLoopResult;
using mvnav::loop::EdgeScenario;

namespace {

ClosedLoopConfig approach(double speed_cm_s, std::uint64_t seed) {
  mvnav::av::set_ffmpeg_log_quiet(true);
  ClosedLoopConfig c;
  c.speed_m_s = speed_cm_s / 100.0;
  c.edge = EdgeScenario::kStairwell;
  c.edge_distance_m = 1.20;
  c.seed = seed;
  c.record_frames = false;
  return c;
}

std::string describe(const ClosedLoopResult& r) {
  return fmt::format(
      "panicked={} ({}) frame {} at {:.2f} s, {:.1f} cm/s; camera->edge at PANIC {:.1f} cm, at stop sent {:.1f} cm, "
      "at standstill {:.1f} cm (front {:.1f} cm); crossed={} stopped={} stops={} frames={}",
      r.panicked, mvnav::to_string(r.panic_reason), r.panic_frame, r.panic_time_s, r.panic_speed_m_s * 100,
      r.camera_edge_at_panic_m * 100, r.camera_edge_at_stop_sent_m * 100, r.camera_edge_at_standstill_m * 100,
      r.front_edge_at_standstill_m * 100, r.camera_crossed, r.stopped, r.robot_stops_before_close, r.frames);
}

}  // namespace

TEST_CASE("closed loop: the robot stops before a stairwell edge at 10, 30 and 50 cm/s", "[loop]") {
  const double speed = GENERATE(10.0, 30.0, 50.0);
  const std::uint64_t seed = GENERATE(11u, 12u, 13u);
  const ClosedLoopResult r = mvnav::loop::run_closed_loop(approach(speed, seed));
  INFO(fmt::format("{} cm/s, seed {}: {}", speed, seed, describe(r)));
  // PANIC raised while the robot was moving and the edge was ahead, inside the detector's
  // bands (the WATCHING band's far end sees ~100 cm): not a false alarm at the start. The
  // reason may be the edge evidence or a fail-safe (the odometry losing FORWARD as the edge
  // fills the view); both must stop the robot.
  REQUIRE(r.panicked);
  CHECK(r.panic_speed_m_s > 0.5 * speed / 100.0);
  CHECK(r.camera_edge_at_panic_m > 0.0);
  CHECK(r.camera_edge_at_panic_m < 1.0);
  // The stop went through the serial link: the robot received exactly that one stop
  // before CLOSE, and came to rest.
  CHECK(r.robot_stops_before_close == 1);
  CHECK(r.robot_at_rest_before_close);
  CHECK(r.stopped);
  CHECK(r.driver_stats.sips > 0);
  CHECK(r.robot_stats.watchdog_trips == 0);
  // The stop command (kAuto): STOP when its braking distance v L + v^2 / (2 x 300 mm/s^2)
  // fits in the camera's nearest view (b = 52.16 cm, ALGORITHMS.md §2) less 10 cm, else
  // E_STOP: STOP at 10 and 30 cm/s (3.3 and 19.5 cm), E_STOP at 50 (49.2 cm).
  const double v = r.panic_speed_m_s;
  CHECK(r.estop_sent == (v * 0.15 + v * v / (2 * 0.3) > 0.5216 - 0.10));
  // Braking took the stated distance from the stop command on: v^2 / (2 x 300 mm/s^2) for
  // STOP, none for E_STOP (the simulated robot stops at once); within the 1 ms stepping.
  CHECK(r.camera_edge_at_stop_sent_m - r.camera_edge_at_standstill_m ==
        Approx(r.estop_sent ? 0.0 : v * v / (2 * 0.3)).margin(0.005));
  // Stopped before the edge: camera foot point and the body's front corners.
  CHECK_FALSE(r.camera_crossed);
  CHECK_FALSE(r.front_crossed);
  CHECK(r.camera_edge_at_standstill_m > 0.0);
  CHECK(r.front_edge_at_standstill_m > 0.0);
  CHECK(r.min_camera_edge_m == Approx(r.camera_edge_at_standstill_m).margin(1e-9));
}

TEST_CASE("closed loop: STOP alone at 50 cm/s needs more room than the camera gives", "[loop]") {
  // The physics the kAuto rule is for: braking from 50 cm/s at 300 mm/s^2 takes 41.7 cm
  // plus 7.5 cm of latency; PANIC comes once the edge reaches the bottom of the image
  // (52 cm) and the bands have seen it for a few frames. The standstill point is where the
  // braking model puts it, whichever side of the edge that is.
  ClosedLoopConfig c = approach(50.0, 11);
  c.stop_command = mvnav::loop::StopCommand::kStop;
  const ClosedLoopResult r = mvnav::loop::run_closed_loop(c);
  INFO(describe(r));
  REQUIRE(r.panicked);
  CHECK_FALSE(r.estop_sent);
  const double v = r.panic_speed_m_s;
  CHECK(v == Approx(0.5).margin(1e-6));
  CHECK(r.camera_edge_at_panic_m - r.camera_edge_at_standstill_m ==
        Approx(v * 0.15 + v * v / (2 * 0.3)).margin(0.006));
  CHECK(r.camera_edge_at_panic_m < 0.5216 + 0.05);
}

TEST_CASE("closed loop: an edge-free run drives its distance with no PANIC and no emergency stop", "[loop]") {
  ClosedLoopConfig c = approach(30.0, 21);
  c.edge = EdgeScenario::kNone;
  c.edge_free_distance_m = 1.2;
  const ClosedLoopResult r = mvnav::loop::run_closed_loop(c);
  INFO(describe(r));
  CHECK_FALSE(r.panicked);
  CHECK(r.false_panic_frames == 0);
  // It drove the whole distance (then the controller's normal stop: one STOP, then braking
  // 0.3^2 / 0.6 = 15 cm) and came to rest.
  CHECK(r.distance_m >= 1.2);
  CHECK(r.distance_m < 1.2 + 0.15 + 0.05);
  CHECK(r.robot_stops_before_close == 1);
  CHECK(r.stopped);
  CHECK(std::isnan(r.camera_edge_at_standstill_m));
}

TEST_CASE("closed loop: white paper and an 18 cm stair step stop the robot too", "[loop]") {
  const EdgeScenario edge = GENERATE(EdgeScenario::kPaper, EdgeScenario::kStep);
  ClosedLoopConfig c = approach(30.0, 31);
  c.edge = edge;
  const ClosedLoopResult r = mvnav::loop::run_closed_loop(c);
  INFO(fmt::format("{}: {}", mvnav::loop::to_string(edge), describe(r)));
  REQUIRE(r.panicked);
  CHECK(r.camera_edge_at_panic_m < 1.0);
  CHECK(r.robot_stops_before_close == 1);
  CHECK(r.stopped);
  CHECK_FALSE(r.camera_crossed);
  CHECK_FALSE(r.front_crossed);
}

TEST_CASE("closed loop: a run is deterministic (virtual time, seeded noise)", "[loop]") {
  ClosedLoopConfig c = approach(30.0, 41);
  c.edge_distance_m = 0.9;
  const ClosedLoopResult a = mvnav::loop::run_closed_loop(c);
  const ClosedLoopResult b = mvnav::loop::run_closed_loop(c);
  CHECK(a.panic_frame == b.panic_frame);
  CHECK(a.final_pose == b.final_pose);
  CHECK(a.standstill_time_s == b.standstill_time_s);
  CHECK(a.driver_stats.commands == b.driver_stats.commands);
}

TEST_CASE("closed loop: bad configurations are refused naming the field", "[loop]") {
  ClosedLoopConfig c;
  c.speed_m_s = 0.0;
  CHECK_THROWS_WITH(mvnav::loop::run_closed_loop(c), Catch::Contains("speed_m_s"));
  c = ClosedLoopConfig{};
  c.latency_s = -0.1;
  CHECK_THROWS_WITH(mvnav::loop::run_closed_loop(c), Catch::Contains("latency_s"));
  c = ClosedLoopConfig{};
  c.sensor.exposure_fraction = 0.5;
  CHECK_THROWS_WITH(mvnav::loop::run_closed_loop(c), Catch::Contains("exposure_fraction"));
}

TEST_CASE("closed loop on arcs: the planar detector stops the robot before the edge, and a normal stop is no PANIC",
          "[loop][arc]") {
  // The Pioneer driven with v and w (radius 2 m left, 1.5 m right), the planar odometry and
  // PrecipiceParams::planar() as mvnav-cliff uses them; the edge is perpendicular to the
  // heading where the arc has run 1.5 m from rest.
  SECTION("a stairwell and an 18 cm step met at the end of an arc") {
    for (const auto& [edge, speed, radius] : {std::tuple{EdgeScenario::kStairwell, 30.0, 2.0},
                                              std::tuple{EdgeScenario::kStep, 20.0, -1.5}}) {
      ClosedLoopConfig c = approach(speed, 31);
      c.edge = edge;
      c.planar = true;
      c.precipice = mvnav::PrecipiceParams::planar();
      c.turn_rad_s = c.speed_m_s / radius;
      mvnav::loop::place_arc_edge(c, 1.5);
      const ClosedLoopResult r = mvnav::loop::run_closed_loop(c);
      INFO(fmt::format("{} at {} cm/s, radius {} m: {}", mvnav::loop::to_string(edge), speed, radius, describe(r)));
      REQUIRE(r.panicked);
      CHECK(r.camera_edge_at_panic_m >= 0.15);
      CHECK(r.camera_edge_at_panic_m < 1.2);
      CHECK(r.stopped);
      CHECK_FALSE(r.camera_crossed);
      CHECK(r.camera_edge_at_standstill_m > 0.0);
    }
  }
  SECTION("an edge-free arc watched through its normal stop (300 mm/s^2)") {
    ClosedLoopConfig c = approach(30.0, 33);
    c.edge = EdgeScenario::kNone;
    c.planar = true;
    c.precipice = mvnav::PrecipiceParams::planar();
    c.turn_rad_s = 0.30 / 2.0;
    c.edge_free_distance_m = 1.0;
    c.observe_stop_s = 1.0;
    const ClosedLoopResult r = mvnav::loop::run_closed_loop(c);
    INFO(describe(r));
    CHECK_FALSE(r.panicked);
    CHECK(r.false_panic_frames == 0);
    CHECK(r.stopped);
    CHECK(r.distance_m >= 1.0);
    CHECK(std::abs(r.final_pose.yaw_rad) > 0.4);  // it did drive an arc
  }
}
