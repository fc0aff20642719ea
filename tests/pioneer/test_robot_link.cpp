// RobotLink, the robot a precipice watch protects, against the simulated robot on a virtual
// clock: driving once told to, "commanded forward" only at speed, STOP or E_STOP by the
// braking rule and only once, the stop on the way out.
#include "catch.hpp"

#include "mvnav/error.hpp"
#include "mvnav/pioneer/protocol.hpp"
#include "mvnav/pioneer/robot_link.hpp"
#include "mvnav/pioneer/sim_robot.hpp"

#include <chrono>
#include <memory>

using namespace mvnav::pioneer;
using namespace std::chrono_literals;

namespace {

/// A link to `robot` on the port's virtual clock; `port` is set to the port it owns.
std::unique_ptr<RobotLink> link_to(SimRobot& robot, SimRobotPort*& port, double drive_m_s) {
  auto owned = std::make_unique<SimRobotPort>(robot);
  port = owned.get();
  DriverOptions o;
  o.clock = port->clock();
  RobotLinkParams p;
  p.drive_m_s = drive_m_s;
  return std::make_unique<RobotLink>(std::move(owned), p, o);
}

/// `span` of robot time, the link serviced every 100 ms as a 10 fps frame loop would.
void run(RobotLink& link, SimRobotPort& port, std::chrono::milliseconds span) {
  for (auto t = 0ms; t < span; t += 100ms) {
    port.idle(100ms);
    link.service();
  }
}

bool ends_with(const Bytes& written, const Bytes& tail) {
  return written.size() >= tail.size() &&
         Bytes(written.end() - static_cast<std::ptrdiff_t>(tail.size()), written.end()) == tail;
}

}  // namespace

TEST_CASE("RobotLink: drives once told to, counts as commanded forward at half speed, STOPs once",
          "[pioneer][robot-link]") {
  SimRobot robot;
  SimRobotPort* port = nullptr;
  auto link = link_to(robot, port, 0.30);
  CHECK(link->describe() == "MvnavSim (Pioneer p2at) on sim:MvnavSim");
  CHECK(robot.stats().sessions_opened == 1);
  run(*link, *port, 300ms);
  CHECK_FALSE(link->commanded_forward());  // not driven yet
  CHECK(robot.vel_setpoint_m_s() == 0.0);
  link->start_driving();
  CHECK(robot.vel_setpoint_m_s() == Approx(0.30));
  port->idle(100ms);
  link->service();
  CHECK_FALSE(link->commanded_forward());  // still speeding up from standstill
  run(*link, *port, 1500ms);
  CHECK(link->state().vel_m_s >= 0.15);
  CHECK(link->commanded_forward());
  // 0.3 m/s: 0.15 s x 0.3 + 0.3^2 / 0.6 = 0.195 m of braking fits the 0.52 m view less 10 cm.
  CHECK_FALSE(link->panic_stop(0.52));
  CHECK(ends_with(port->written(), encode_command(Command::kStop)));
  CHECK(link->stops_sent() == 1);
  CHECK_FALSE(link->commanded_forward());
  CHECK_FALSE(link->panic_stop(0.52));  // already stopped: nothing more is sent
  link->stop();
  CHECK(link->stops_sent() == 1);
  run(*link, *port, 2000ms);
  CHECK(robot.true_vel_m_s() == 0.0);
}

TEST_CASE("RobotLink: E_STOP when a gentle stop would not end short of the view", "[pioneer][robot-link]") {
  SimRobot robot;
  SimRobotPort* port = nullptr;
  auto link = link_to(robot, port, 0.50);
  link->start_driving();
  run(*link, *port, 2500ms);
  REQUIRE(link->state().vel_m_s > 0.45);
  CHECK(link->panic_stop(0.52));
  CHECK(ends_with(port->written(), encode_command(Command::kEStop)));
  robot.advance(0.05);
  CHECK(robot.true_vel_m_s() == 0.0);
}

TEST_CASE("RobotLink: a robot only to be stopped is never driven, the link stops the robot on the way out",
          "[pioneer][robot-link]") {
  SimRobot robot;
  SimRobotPort* port = nullptr;
  auto link = link_to(robot, port, 0.0);
  link->start_driving();
  CHECK(robot.vel_setpoint_m_s() == 0.0);
  CHECK_FALSE(link->commanded_forward());
  const std::uint64_t stops = robot.stats().stops;
  link.reset();  // STOP and CLOSE
  CHECK(robot.stats().stops > stops);
  CHECK(robot.session() != SimSession::kOpen);
}

TEST_CASE("RobotLink: a lost link is an error, and a bad braking rule is refused", "[pioneer][robot-link]") {
  SimRobot robot;
  SimRobotPort* port = nullptr;
  auto link = link_to(robot, port, 0.2);
  port->disconnect();
  CHECK_THROWS_AS(link->service(), SerialError);
  SimRobot other;
  RobotLinkParams bad;
  bad.braking.decel_m_s2 = 0.0;
  CHECK_THROWS_AS(RobotLink(std::make_unique<SimRobotPort>(other), bad), mvnav::ConfigError);
  CHECK_THROWS_AS(RobotLink(std::unique_ptr<SerialPort>{}, RobotLinkParams{}), mvnav::ConfigError);
}

TEST_CASE("RobotLink: its log row is the wheel log's row of its own state", "[pioneer][robot-link]") {
  SimRobot robot;
  SimRobotPort* port = nullptr;
  auto link = link_to(robot, port, 0.30);
  link->start_driving();
  run(*link, *port, 1000ms);
  const mvnav::VOdometry visual(mvnav::CameraSetup{});
  const mvnav::WatchedRobot& watched = *link;
  CHECK(watched.log_row(7, 0.7, visual) ==
        format_wheel_log_row(7, 0.7, 0.0, 0.0, link->state(), link->commanded_forward()));
  CHECK(link->state().distance_m > 0.0);
}
