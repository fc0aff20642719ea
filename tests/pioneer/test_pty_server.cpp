// PtyServer: the simulated robot served in real time on a pseudo-terminal, as
// mvnav-pioneer-sim does: a driver session through the pty's slave, the caller's turn
// callback, and each way serve() ends.
#include "catch.hpp"

#include "mvnav/pioneer/driver.hpp"
#include "mvnav/pioneer/pty_server.hpp"
#include "mvnav/pioneer/serial_port.hpp"
#include "mvnav/pioneer/sim_robot.hpp"

#include <atomic>
#include <chrono>
#include <exception>
#include <string>
#include <thread>

using namespace mvnav::pioneer;
using namespace std::chrono_literals;

TEST_CASE("PtyServer: a session through the pty, then the end after the session closed", "[pioneer][pty]") {
  SimRobot robot;
  PtyServer pty;
  REQUIRE(pty.slave_name().rfind("/dev/pts/", 0) == 0);
  int turns = 0;
  PtyServeOptions o;
  o.exit_after_close = true;
  o.max_seconds = 20.0;
  o.on_turn = [&](const SimRobot&) { ++turns; };
  std::string name, error;
  std::thread client([&] {
    try {
      PosixSerialPort port(pty.slave_name());
      PioneerDriver d(port);
      name = d.connect().name;
      d.poll(300ms);
      d.close();
    } catch (const std::exception& e) {
      error = e.what();
    }
  });
  const PtyServeResult r = pty.serve(robot, o);
  client.join();
  CHECK(error.empty());
  CHECK(r.end == PtyServeEnd::kSessionClosed);
  CHECK(name == "MvnavSim");
  CHECK(robot.stats().sessions_opened == 1);
  CHECK(robot.stats().sessions_closed == 1);
  CHECK(turns > 10);
  CHECK(robot.time_s() > 0.2);
}

TEST_CASE("PtyServer: serve() ends at max_seconds and at the stop flag", "[pioneer][pty]") {
  SimRobot robot;
  PtyServer pty;
  PtyServeOptions o;
  o.max_seconds = 0.3;
  int waits_cut = 0;
  o.next_due_s = [&] {
    ++waits_cut;
    return robot.time_s();
  };
  const auto t0 = std::chrono::steady_clock::now();
  CHECK(pty.serve(robot, o).end == PtyServeEnd::kMaxSeconds);
  CHECK(std::chrono::steady_clock::now() - t0 < 2s);
  CHECK(robot.time_s() > 0.3);
  CHECK(waits_cut > 0);
  std::atomic<bool> stop{true};
  PtyServeOptions s;
  s.stop = &stop;
  CHECK(pty.serve(robot, s).end == PtyServeEnd::kStopped);
}
