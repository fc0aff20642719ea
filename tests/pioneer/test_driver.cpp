// PioneerDriver sessions against a scripted fake port and against the simulated robot on a
// virtual clock: handshake bytes, factor choice, timeouts, stale-session recovery, fault
// injection, keep-alive versus the 2 s watchdog, driving, and a port that disappears.
#include "catch.hpp"
#include "fake_serial_port.hpp"

#include "mvnav/error.hpp"
#include "mvnav/pioneer/driver.hpp"
#include "mvnav/pioneer/sim_robot.hpp"

#include <atomic>
#include <chrono>
#include <cmath>
#include <numbers>

using namespace mvnav::pioneer;
using mvnav::test::FakeSerialPort;
using namespace std::chrono_literals;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

DriverOptions on_clock(std::function<std::chrono::steady_clock::time_point()> clock) {
  DriverOptions o;
  o.clock = std::move(clock);
  return o;
}

// A scripted robot on the fake port: echoes SYNCs, answers SYNC2, sends a SIP on OPEN.
void script_robot(FakeSerialPort& port, const std::string& subclass) {
  port.on_packet = [subclass](FakeSerialPort& p, const Packet& packet) {
    if (packet.type == 0 || packet.type == 1) {
      if (p.writes().size() <= 2) p.push(Packet{packet.type, {}});
    }
    if (packet.type == 2 && p.writes().size() == 3) p.push(identity_packet({"Bot", "Pioneer", subclass}));
    if (packet.type == 1 && p.writes().size() == 4) p.push(standard_sip_packet(StandardSip{}));
  };
}

void run_for(PioneerDriver& d, std::chrono::milliseconds span, std::chrono::milliseconds cycle = 100ms) {
  const double end = d.session_time_s() + std::chrono::duration<double>(span).count();
  while (d.session_time_s() < end - 1e-9) d.poll(cycle);
}

}  // namespace

TEST_CASE("the handshake sends SYNC0, SYNC1, SYNC2, OPEN, PULSE and picks factors by subclass", "[pioneer][driver]") {
  FakeSerialPort port;
  script_robot(port, "p2at8+");
  PioneerDriver driver(port, on_clock(port.clock()));
  const Identity& id = driver.connect();
  CHECK(id == Identity{"Bot", "Pioneer", "p2at8+"});
  CHECK(driver.is_open());
  CHECK(driver.params().dist_conv_mm == 0.465);
  REQUIRE(port.writes().size() == 5);
  const int expected[] = {0, 1, 2, 1, 0};
  for (int i = 0; i < 5; ++i) {
    CHECK(port.writes()[static_cast<std::size_t>(i)].packet.type == expected[i]);
    CHECK(port.writes()[static_cast<std::size_t>(i)].packet.data.empty());
  }
  CHECK(driver.state().sip_count == 1);
}

TEST_CASE("a robot that never answers gives a clear timeout error, quickly", "[pioneer][driver]") {
  FakeSerialPort port("/dev/ttyUSB7");
  DriverOptions o = on_clock(port.clock());
  o.sync_attempts = 3;
  o.reply_timeout = 400ms;
  PioneerDriver driver(port, o);
  const auto start = port.now();
  const auto real_start = std::chrono::steady_clock::now();
  CHECK_THROWS_AS(driver.connect(), TimeoutError);
  try {
    driver.connect();
  } catch (const TimeoutError& e) {
    CHECK_THAT(e.what(), Catch::Contains("/dev/ttyUSB7") && Catch::Contains("no reply to SYNC0 after 3 tries"));
  }
  // 3 tries of 0.4 s each per attempt on the driver's clock, no real waiting.
  CHECK(port.now() - start == 2 * 3 * 400ms);
  CHECK(std::chrono::steady_clock::now() - real_start < 1s);
  CHECK_FALSE(driver.is_open());
}

TEST_CASE("an interrupt ends the handshake with a silent robot within 50 ms", "[pioneer][driver]") {
  FakeSerialPort port("/dev/ttyUSB7");
  std::atomic<bool> interrupt{false};
  DriverOptions o = on_clock(port.clock());
  o.interrupt = &interrupt;
  PioneerDriver driver(port, o);
  const auto start = port.now();
  port.on_idle = [&](FakeSerialPort& p) {
    if (p.now() - start >= 300ms) interrupt = true;  // Ctrl-C 0.3 s into a 2 s handshake
  };
  CHECK_THROWS_AS(driver.connect(), mvnav::Interrupted);
  CHECK(port.now() - start <= 350ms);
  CHECK_FALSE(driver.is_open());
  interrupt = false;  // without the flag the same robot times out as before
  o.interrupt = nullptr;
  PioneerDriver plain(port, o);
  CHECK_THROWS_AS(plain.connect(), TimeoutError);
}

TEST_CASE("an unknown subclass is refused unless factors are given", "[pioneer][driver]") {
  FakeSerialPort port;
  script_robot(port, "p9xx");
  {
    PioneerDriver driver(port, on_clock(port.clock()));
    CHECK_THROWS_WITH(driver.connect(), Catch::Contains("subclass 'p9xx'") && Catch::Contains("p2at, p2at8"));
    CHECK(port.writes().back().packet.type == 2);  // CLOSE sent back
  }
  FakeSerialPort port2;
  script_robot(port2, "p9xx");
  DriverOptions o = on_clock(port2.clock());
  o.params = *params_for_subclass("p2at");
  PioneerDriver driver(port2, o);
  CHECK_NOTHROW(driver.connect());
}

TEST_CASE("bad driver options are refused, naming the field", "[pioneer][driver]") {
  FakeSerialPort port;
  DriverOptions o;
  o.keepalive = 600ms;
  CHECK_THROWS_WITH(PioneerDriver(port, o), Catch::Contains("keepalive"));
  o = {};
  o.sync_attempts = 0;
  CHECK_THROWS_WITH(PioneerDriver(port, o), Catch::Contains("sync_attempts"));
  PioneerDriver idle(port);
  CHECK_THROWS_WITH(idle.set_velocity(0.1, 0), Catch::Contains("needs an open session"));
}

TEST_CASE("a session with the simulated robot: drive forward, stop, close", "[pioneer][driver]") {
  SimRobot robot;
  SimRobotPort port(robot);
  PioneerDriver driver(port, on_clock(port.clock()));
  CHECK(driver.connect().name == "MvnavSim");
  driver.enable_motors();
  REQUIRE(driver.wait_for_motors(true, 1s));
  driver.set_velocity(0.2, 0.0);
  run_for(driver, 2000ms);
  driver.stop();
  REQUIRE(driver.wait_until_stopped(3s));
  // Symmetric accel/decel limits: the ramp-up loss equals the coast-down gain, so the
  // distance is v * T up to the 100 ms SIP granularity of the stop decision.
  CHECK(robot.true_distance_m() == Approx(0.4).margin(0.021));
  CHECK(robot.true_pose().y_m == Approx(0.0).margin(1e-9));
  // The driver's wheel odometry agrees with the truth to the 1.32 mm counter resolution.
  CHECK(driver.state().pose.x_m == Approx(robot.true_pose().x_m).margin(0.002));
  driver.close();
  CHECK(robot.session() == SimSession::kWaitSync0);
  CHECK(robot.stats().sessions_closed == 1);
  CHECK(robot.stats().watchdog_trips == 0);
}

TEST_CASE("turning on the spot: the heading matches the commanded rotation", "[pioneer][driver]") {
  SimRobot robot;
  SimRobotPort port(robot);
  PioneerDriver driver(port, on_clock(port.clock()));
  driver.connect();
  driver.enable_motors();
  driver.set_velocity(0.0, 20 * kDeg);
  run_for(driver, 2000ms);
  driver.stop();
  REQUIRE(driver.wait_until_stopped(3s));
  CHECK(robot.true_heading_change_rad() / kDeg == Approx(40.0).margin(2.1));
  CHECK(robot.true_distance_m() == Approx(0.0).margin(1e-9));
  CHECK(driver.state().pose.yaw_rad == Approx(robot.true_pose().yaw_rad).margin(0.002));
}

TEST_CASE("keep-alive: polling keeps the watchdog quiet, a stalled caller lets it stop the robot", "[pioneer][driver]") {
  SimRobot robot;
  SimRobotPort port(robot);
  PioneerDriver driver(port, on_clock(port.clock()));
  driver.connect();
  driver.enable_motors();
  driver.set_velocity(0.3, 0.0);
  run_for(driver, 6000ms, 250ms);
  CHECK(robot.stats().watchdog_trips == 0);
  CHECK(robot.stats().longest_silence_s <= 0.5);
  CHECK(driver.stats().pulses >= 10);
  CHECK(robot.true_vel_m_s() == Approx(0.3));
  // The caller hangs for 3 s: the robot stops by itself (fail safe) ...
  port.idle(3000ms);
  CHECK(robot.watchdog_tripped());
  CHECK(robot.true_vel_m_s() == 0.0);
  // ... and the driver notices the stale SIPs it must now read, then the robot resumes.
  run_for(driver, 2000ms);
  CHECK(robot.true_vel_m_s() == Approx(0.3));
}

TEST_CASE("motors disabled: velocity commands do not move the robot", "[pioneer][driver]") {
  SimRobot robot;
  SimRobotPort port(robot);
  PioneerDriver driver(port, on_clock(port.clock()));
  driver.connect();
  driver.set_velocity(0.3, 0.0);
  run_for(driver, 1000ms);
  CHECK(robot.true_distance_m() == 0.0);
  CHECK_FALSE(driver.state().motors_enabled);
  CHECK_FALSE(driver.wait_for_motors(true, 300ms));
}

TEST_CASE("connecting to a robot left open by an earlier client", "[pioneer][driver]") {
  SimRobotOptions o;
  o.faults.stale_open = true;
  SimRobot robot(o);
  SimRobotPort port(robot);
  port.idle(500ms);  // SIPs already queued on the line
  PioneerDriver driver(port, on_clock(port.clock()));
  driver.connect();
  CHECK(driver.stats().stale_sessions_closed == 1);
  CHECK(robot.stats().sessions_closed == 1);
  CHECK(robot.stats().sessions_opened == 1);
  CHECK(robot.session() == SimSession::kOpen);
}

TEST_CASE("fault injection on the link: bad checksums, split packets, garbage", "[pioneer][driver]") {
  SimRobotOptions o;
  o.faults.bad_checksum_every = 4;
  o.faults.split_packets = true;
  o.faults.leading_garbage_bytes = 5;
  SimRobot robot(o);
  SimRobotPort port(robot);
  PioneerDriver driver(port, on_clock(port.clock()));
  driver.connect();
  driver.enable_motors();
  driver.set_velocity(0.1, 0.0);
  run_for(driver, 2000ms);
  const DriverStats s = driver.stats();
  CHECK(s.parser.bad_checksums >= 4);
  CHECK(s.parser.skipped_bytes >= 5 * 20);
  CHECK(s.sips >= 14);
  CHECK(s.sips + s.parser.bad_checksums >= 19);
  CHECK(driver.state().pose.x_m == Approx(robot.odometry_pose().x_m).margin(0.025));
}

TEST_CASE("crossing the 43 m X rollover keeps the wheel-odometry pose continuous", "[pioneer][driver]") {
  SimRobotOptions o;
  o.start_pose.x_m = 0x7F80 * 1.32 / 1000.0;  // 0.17 m before the counter wraps
  SimRobot robot(o);
  SimRobotPort port(robot);
  PioneerDriver driver(port, on_clock(port.clock()));
  driver.connect();
  driver.enable_motors();
  driver.set_velocity(0.3, 0.0);
  run_for(driver, 2000ms);
  CHECK(driver.last_sip().x_raw < 0x1000);  // the raw counter wrapped
  CHECK(driver.state().pose.x_m == Approx(robot.odometry_pose().x_m).margin(0.002));
  CHECK(driver.state().pose.x_m > 43.2);
}

TEST_CASE("encoder error shows in the wheel odometry, not in the true pose", "[pioneer][driver]") {
  SimRobotOptions o;
  o.encoder.scale = 1.07;  // the thesis' 6-9 % encoder error
  SimRobot robot(o);
  SimRobotPort port(robot);
  PioneerDriver driver(port, on_clock(port.clock()));
  driver.connect();
  driver.enable_motors();
  driver.set_velocity(0.2, 0.0);
  run_for(driver, 3000ms);
  driver.stop();
  driver.wait_until_stopped(3s);
  CHECK(driver.state().distance_m / robot.true_distance_m() == Approx(1.07).margin(0.01));
}

TEST_CASE("a port that disappears mid-drive: clear error, stop attempted, robot stops", "[pioneer][driver]") {
  SimRobot robot;
  SimRobotPort port(robot);
  PioneerDriver driver(port, on_clock(port.clock()));
  driver.connect();
  driver.enable_motors();
  driver.set_velocity(0.3, 0.0);
  run_for(driver, 1000ms);
  port.disconnect();
  CHECK_THROWS_WITH(driver.poll(100ms), Catch::Contains("sim:MvnavSim") && Catch::Contains("disappeared"));
  const std::size_t before = port.written().size();
  CHECK_FALSE(driver.try_stop());
  const Bytes stop = encode_command(Command::kStop);
  REQUIRE(port.written().size() == before + stop.size());
  CHECK(Bytes(port.written().end() - static_cast<std::ptrdiff_t>(stop.size()), port.written().end()) == stop);
  // The STOP never arrived; the robot's watchdog brings it to rest (fail safe).
  robot.advance(3.5);
  CHECK(robot.true_vel_m_s() == 0.0);
}

TEST_CASE("SIPs that stop arriving: link-lost timeout naming the device", "[pioneer][driver]") {
  FakeSerialPort port("/dev/ttyS3");
  script_robot(port, "p2at");
  PioneerDriver driver(port, on_clock(port.clock()));
  driver.connect();
  CHECK_NOTHROW(driver.poll(500ms));
  CHECK_THROWS_WITH(run_for(driver, 2000ms),
                    Catch::Contains("/dev/ttyS3") && Catch::Contains("no SIP from the robot") && Catch::Contains("link lost"));
  // Keep-alive went out meanwhile: never more than 400 ms between host packets.
  for (std::size_t i = 1; i < port.writes().size(); ++i)
    CHECK(port.writes()[i].time - port.writes()[i - 1].time <= 400ms);
}

TEST_CASE("a controller reset ends the session with a clear error", "[pioneer][driver]") {
  FakeSerialPort port;
  script_robot(port, "p2at");
  PioneerDriver driver(port, on_clock(port.clock()));
  driver.connect();
  port.push(Packet{0xFF, {}});
  CHECK_THROWS_WITH(driver.poll(100ms), Catch::Contains("reset"));
  CHECK_FALSE(driver.is_open());
}

TEST_CASE("the destructor of an open session sends STOP and CLOSE", "[pioneer][driver]") {
  FakeSerialPort port;
  script_robot(port, "p2at");
  {
    PioneerDriver driver(port, on_clock(port.clock()));
    driver.connect();
  }
  const auto& w = port.writes();
  REQUIRE(w.size() >= 2);
  CHECK(w[w.size() - 2].packet.type == 0x1D);
  CHECK(w.back().packet.type == 2);
}

TEST_CASE("velocity commands: rounding, clamping to the model's limits, VEL2", "[pioneer][driver]") {
  FakeSerialPort port;
  script_robot(port, "p2at");
  PioneerDriver driver(port, on_clock(port.clock()));
  driver.connect();
  const std::size_t n = port.writes().size();
  driver.set_velocity(5.0, -10.0);  // beyond 1200 mm/s and 300 deg/s
  driver.set_velocity(-0.1234, 10.4 * kDeg);
  driver.set_wheel_velocities(0.2, -0.1);
  const auto& w = port.writes();
  REQUIRE(w.size() == n + 5);
  CHECK(int_argument(w[n].packet) == 1200);
  CHECK(int_argument(w[n + 1].packet) == -300);
  CHECK(int_argument(w[n + 2].packet) == -123);
  CHECK(int_argument(w[n + 3].packet) == 10);
  CHECK(w[n + 4].packet.type == 32);
  const Vel2Units u = split_vel2_argument(*int_argument(w[n + 4].packet));
  CHECK(u.left == 10);
  CHECK(u.right == -5);
  CHECK_THROWS_AS(driver.set_velocity(std::nan(""), 0), mvnav::ConfigError);
}

TEST_CASE("poll(0) after a busy spell reads the SIPs that queued up: no false link loss", "[pioneer][driver]") {
  // A frame loop calls poll(0) once per frame; if the caller was busy for longer than the
  // link-lost timeout (1 s) while the robot kept sending, the queued SIPs prove the link.
  SimRobot robot;
  SimRobotPort port(robot);
  PioneerDriver driver(port, on_clock(port.clock()));
  driver.connect();
  port.idle(1500ms);  // the caller is busy; SIPs keep arriving at 10 Hz
  int sips = 0;
  REQUIRE_NOTHROW(sips = driver.poll(0ms));
  CHECK(sips >= 10);
  // And with nothing pending for longer than the timeout, poll(0) does report the loss.
  port.disconnect();
  port.idle(1500ms);
  CHECK_THROWS(driver.poll(0ms));
}
