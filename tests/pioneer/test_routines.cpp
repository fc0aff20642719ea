// The mvnav-pioneer routines on the simulated robot and a virtual clock: a timed drive ends
// at its time (or at the interrupt), stop_and_close / stop_and_wait leave it at rest, SIPs
// stream for their time, and an error while driving sends STOP before it propagates.
#include "catch.hpp"

#include "mvnav/error.hpp"
#include "mvnav/pioneer/driver.hpp"
#include "mvnav/pioneer/protocol.hpp"
#include "mvnav/pioneer/routines.hpp"
#include "mvnav/pioneer/sim_robot.hpp"

#include <atomic>
#include <chrono>

using namespace mvnav::pioneer;
using namespace std::chrono_literals;

namespace {

DriverOptions on_clock(const SimRobotPort& port) {
  DriverOptions o;
  o.clock = port.clock();
  return o;
}

}  // namespace

TEST_CASE("routines: drive_for drives its time, stop_and_close leaves the robot at rest", "[pioneer][routines]") {
  SimRobot robot;
  SimRobotPort port(robot);
  PioneerDriver d(port, on_clock(port));
  d.connect();
  int polls = 0;
  double last_elapsed = 0.0;
  const DriveOutcome out = drive_for(d, {0.2, 0.0, 2.0}, "sim", nullptr, [&](double elapsed_s) {
    ++polls;
    CHECK(elapsed_s >= last_elapsed);
    last_elapsed = elapsed_s;
  });
  CHECK_FALSE(out.interrupted);
  CHECK(out.driven_s >= 2.0);
  CHECK(out.driven_s < 2.1);
  CHECK(polls >= 40);  // at least every 50 ms
  CHECK(robot.vel_setpoint_m_s() == Approx(0.2));
  CHECK(stop_and_close(d, 4000ms));
  CHECK(robot.true_vel_m_s() == 0.0);
  CHECK_FALSE(d.is_open());
  // 2 s at 0.2 m/s: the speed-up and stop ramps are symmetric, so about 0.4 m.
  CHECK(robot.true_distance_m() == Approx(0.40).margin(0.03));
}

TEST_CASE("routines: the interrupt ends a drive early, stop_and_wait waits for rest", "[pioneer][routines]") {
  SimRobot robot;
  SimRobotPort port(robot);
  PioneerDriver d(port, on_clock(port));
  d.connect();
  std::atomic<bool> interrupt{false};
  const DriveOutcome out = drive_for(d, {0.3, 0.0, 10.0}, "sim", &interrupt, [&](double elapsed_s) {
    if (elapsed_s >= 0.5) interrupt.store(true);
  });
  CHECK(out.interrupted);
  CHECK(out.driven_s == Approx(0.5).margin(0.06));
  interrupt.store(false);
  CHECK(stop_and_wait(d, 12, 250ms));
  CHECK(robot.true_vel_m_s() == 0.0);
  CHECK_FALSE(d.is_open());
}

TEST_CASE("routines: stream_sips calls back per SIP for its time, then stops and closes", "[pioneer][routines]") {
  SimRobot robot;
  SimRobotPort port(robot);
  PioneerDriver d(port, on_clock(port));
  d.connect();
  int sips = 0;
  double last_t = -1.0;
  stream_sips(d, 1.0, nullptr, [&](double t, const RobotState& s) {
    ++sips;
    CHECK(t > last_t);
    last_t = t;
    CHECK(s.battery_v == Approx(12.8).margin(0.1));
  });
  CHECK(sips >= 9);
  CHECK(sips <= 11);
  CHECK_FALSE(d.is_open());
}

TEST_CASE("routines: an error while driving sends STOP before it propagates", "[pioneer][routines]") {
  SimRobot robot;
  SimRobotPort port(robot);
  PioneerDriver d(port, on_clock(port));
  d.connect();
  CHECK_THROWS_AS(drive_for(d, {0.3, 0.0, 5.0}, "sim", nullptr,
                            [&](double elapsed_s) {
                              if (elapsed_s > 1.0) port.disconnect();
                            }),
                  SerialError);
  const Bytes stop = encode_command(Command::kStop);
  REQUIRE(port.written().size() >= stop.size());
  CHECK(Bytes(port.written().end() - static_cast<std::ptrdiff_t>(stop.size()), port.written().end()) == stop);
}
