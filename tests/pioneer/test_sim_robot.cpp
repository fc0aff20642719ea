// The simulated Pioneer (pioneer-protocol.md §10) driven byte by byte: session state
// machine, SIP cadence, motors disabled until ENABLE, acceleration limits, watchdog,
// kinematics against closed-form motion, encoder error, and fault injection.
#include "catch.hpp"

#include "mvnav/error.hpp"
#include "mvnav/pioneer/sim_robot.hpp"

#include <cmath>
#include <numbers>
#include <vector>

using namespace mvnav::pioneer;

namespace {

constexpr double kPi = std::numbers::pi;

// Everything the robot sent since the last call, as packets.
std::vector<Packet> drain(SimRobot& robot, PacketParser& parser) {
  std::vector<Packet> out;
  for (const Bytes& chunk : robot.take_output()) {
    parser.feed(chunk);
    while (auto p = parser.next()) out.push_back(*p);
  }
  return out;
}

void send(SimRobot& robot, const Bytes& b) { robot.receive(b); }

// Handshake + OPEN, leaving the output drained.
void open_session(SimRobot& robot) {
  PacketParser parser;
  send(robot, encode_command(Command::kSync0));
  send(robot, encode_command(Command::kSync1));
  send(robot, encode_command(Command::kSync2));
  send(robot, encode_command(Command::kOpen));
  REQUIRE(robot.session() == SimSession::kOpen);
  drain(robot, parser);
}

SimRobotOptions stiff() {  // near-instant acceleration, for closed-form kinematics
  SimRobotOptions o;
  o.trans_accel_m_s2 = o.trans_decel_m_s2 = 1e6;
  o.rot_accel_rad_s2 = o.rot_decel_rad_s2 = 1e6;
  return o;
}

}  // namespace

TEST_CASE("the handshake: SYNC echoes, the identity reply, order enforced", "[pioneer][sim]") {
  SimRobotOptions o;
  o.identity = {"MyP2AT", "Pioneer", "p2at"};
  SimRobot robot(o);
  CHECK(robot.session() == SimSession::kWaitSync0);
  send(robot, encode_command(Command::kSync1));  // out of order: ignored
  CHECK_FALSE(robot.has_output());
  send(robot, encode_command(Command::kSync0));
  auto out = robot.take_output();
  REQUIRE(out.size() == 1);
  CHECK(out[0] == encode_command(Command::kSync0));
  send(robot, encode_command(Command::kSync2));  // out of order: back to expecting SYNC0
  CHECK_FALSE(robot.has_output());
  CHECK(robot.session() == SimSession::kWaitSync0);
  send(robot, encode_command(Command::kSync0));
  send(robot, encode_command(Command::kSync1));
  send(robot, encode_command(Command::kSync2));
  out = robot.take_output();
  REQUIRE(out.size() == 3);
  CHECK(out[1] == encode_command(Command::kSync1));
  CHECK(to_hex(out[2]) ==
        "FA FB 17 02 4D 79 50 32 41 54 00 50 69 6F 6E 65 65 72 00 70 32 61 74 00 6A C0");  // spec §3
  CHECK(robot.session() == SimSession::kConnected);
}

TEST_CASE("a SIP every 100 ms while open, none before OPEN or after CLOSE", "[pioneer][sim]") {
  for (bool aria_form : {false, true}) {
    SimRobot robot;
    PacketParser parser;
    robot.advance(1.0);
    CHECK_FALSE(robot.has_output());
    send(robot, encode_command(Command::kSync0));
    send(robot, encode_command(Command::kSync1));
    send(robot, encode_command(Command::kSync2));
    drain(robot, parser);
    robot.advance(0.5);
    CHECK_FALSE(robot.has_output());  // connected, not open
    send(robot, aria_form ? encode_command(Command::kOpen, 1) : encode_command(Command::kOpen));
    robot.advance(1.0);
    const auto sips = drain(robot, parser);
    CHECK(sips.size() == 10);
    for (const Packet& p : sips) CHECK(p.type == kSipStopped);
    send(robot, aria_form ? encode_command(Command::kClose, 1) : encode_command(Command::kClose));
    CHECK(robot.session() == SimSession::kWaitSync0);
    robot.advance(1.0);
    CHECK(drain(robot, parser).empty());
  }
}

TEST_CASE("motors stay disabled until ENABLE 1, acceleration is limited", "[pioneer][sim]") {
  SimRobot robot;  // TransAccel 300 mm/s^2
  open_session(robot);
  send(robot, encode_command(Command::kVel, 300));
  robot.advance(1.0);
  CHECK(robot.true_vel_m_s() == 0.0);
  CHECK(robot.true_distance_m() == 0.0);
  PacketParser parser;
  auto sips = drain(robot, parser);
  CHECK_FALSE(decode_standard_sip(sips.back())->motors_enabled());

  send(robot, encode_command(Command::kEnable, 1));
  robot.advance(0.5);
  CHECK(robot.true_vel_m_s() == Approx(0.15).margin(1e-9));
  CHECK(robot.true_distance_m() == Approx(0.5 * 0.3 * 0.25).margin(1e-9));  // a t^2 / 2
  robot.advance(0.6);
  CHECK(robot.true_vel_m_s() == Approx(0.3).margin(1e-12));
  sips = drain(robot, parser);
  const auto last = decode_standard_sip(sips.back());
  CHECK(last->motors_enabled());
  CHECK(last->moving);
  CHECK(last->left_vel_raw == 300);
  CHECK(last->right_vel_raw == 300);

  // STOP decelerates at TransDecel; E_STOP stops at once.
  send(robot, encode_command(Command::kStop));
  robot.advance(0.5);
  CHECK(robot.true_vel_m_s() == Approx(0.15).margin(1e-9));
  send(robot, encode_command(Command::kVel, 300));
  robot.advance(0.1);
  send(robot, encode_command(Command::kEStop));
  CHECK(robot.true_vel_m_s() == 0.0);
  robot.advance(0.1);
  sips = drain(robot, parser);
  CHECK(sips.back().type == kSipStopped);
  CHECK(robot.stats().stops == 2);
}

TEST_CASE("the watchdog stops the robot after 2 s of silence and resumes on the next packet", "[pioneer][sim]") {
  SimRobot robot(stiff());
  open_session(robot);
  send(robot, encode_command(Command::kEnable, 1));
  send(robot, encode_command(Command::kVel, 200));
  robot.advance(1.9);
  CHECK(robot.true_vel_m_s() == Approx(0.2));
  CHECK_FALSE(robot.watchdog_tripped());
  robot.advance(0.2);
  CHECK(robot.watchdog_tripped());
  CHECK(robot.true_vel_m_s() == 0.0);
  CHECK(robot.vel_setpoint_m_s() == Approx(0.2));  // remembered
  CHECK(robot.stats().watchdog_trips == 1);
  send(robot, encode_command(Command::kPulse));
  robot.advance(0.1);
  CHECK_FALSE(robot.watchdog_tripped());
  CHECK(robot.true_vel_m_s() == Approx(0.2));
  CHECK(robot.stats().longest_silence_s == Approx(2.1).margin(1e-6));
}

TEST_CASE("pose integration matches closed-form straight, turn and arc motion", "[pioneer][sim]") {
  struct Case {
    int vel_mm_s;
    int rvel_deg_s;
  };
  for (const Case c : {Case{250, 0}, Case{0, 30}, Case{-150, 0}, Case{200, -45}}) {
    SimRobot robot(stiff());
    open_session(robot);
    send(robot, encode_command(Command::kEnable, 1));
    send(robot, encode_command(Command::kVel, c.vel_mm_s));
    send(robot, encode_command(Command::kRVel, c.rvel_deg_s));
    const double t = 2.0;
    robot.advance(t);
    const double v = c.vel_mm_s / 1000.0;
    const double w = c.rvel_deg_s * kPi / 180.0;
    const double th = w * t;
    const double x = w == 0.0 ? v * t : v / w * std::sin(th);
    const double y = w == 0.0 ? 0.0 : v / w * (1.0 - std::cos(th));
    INFO("v " << c.vel_mm_s << " mm/s, w " << c.rvel_deg_s << " deg/s");
    CHECK(robot.true_pose().x_m == Approx(x).margin(2e-4));
    CHECK(robot.true_pose().y_m == Approx(y).margin(2e-4));
    CHECK(robot.true_heading_change_rad() == Approx(th).margin(1e-4));
    CHECK(robot.true_distance_m() == Approx(std::abs(v) * t).margin(1e-4));
    // The reported SIP: XPOS = round(x / 1.32 mm) & 0x7FFF, THPOS = round(th / (2 pi / 4096)).
    PacketParser parser;
    const auto sips = drain(robot, parser);
    const auto s = decode_standard_sip(sips.back());
    REQUIRE(s);
    const mvnav::Pose2& odo = robot.odometry_pose();
    CHECK(s->x_raw == (std::llround(odo.x_m * 1000.0 / 1.32) & 0x7FFF));
    CHECK(s->heading_raw == std::lround(odo.yaw_rad / (kPi / 2048)));
    // Wheel speeds: R - L = 2 w / DiffConv (spec §10).
    CHECK(s->right_vel_raw - s->left_vel_raw == Approx(2 * w / 0.0034).margin(1.0));
  }
}

TEST_CASE("VEL2 drives the wheels independently", "[pioneer][sim]") {
  SimRobot robot(stiff());
  open_session(robot);
  send(robot, encode_command(Command::kEnable, 1));
  send(robot, encode_command(Command::kVel2, vel2_argument(10, -5)));  // L 200, R -100 mm/s
  CHECK(robot.vel_setpoint_m_s() == Approx(0.05));
  CHECK(robot.rot_vel_setpoint_rad_s() == Approx(-150 * 0.0034));
}

TEST_CASE("encoder error: the reported odometry is scaled and drifts, the true pose is not", "[pioneer][sim]") {
  SimRobotOptions o = stiff();
  o.encoder.scale = 1.07;
  o.encoder.drift_rad_per_m = 0.05;
  SimRobot robot(o);
  open_session(robot);
  send(robot, encode_command(Command::kEnable, 1));
  send(robot, encode_command(Command::kVel, 200));
  robot.advance(1.5);
  send(robot, encode_command(Command::kPulse));  // keep the watchdog quiet
  robot.advance(1.0);  // 0.5 m in all
  CHECK(robot.true_pose().x_m == Approx(0.5).margin(1e-4));
  CHECK(robot.true_pose().yaw_rad == Approx(0.0).margin(1e-12));
  CHECK(robot.odometry_pose().yaw_rad == Approx(0.05 * 0.5).margin(1e-4));
  CHECK(std::hypot(robot.odometry_pose().x_m, robot.odometry_pose().y_m) == Approx(0.535).margin(1e-3));
}

TEST_CASE("fault injection: bad checksums, split packets, garbage, stale session, rollover", "[pioneer][sim]") {
  SECTION("every 3rd SIP has a bad checksum") {
    SimRobotOptions o;
    o.faults.bad_checksum_every = 3;
    SimRobot robot(o);
    open_session(robot);
    robot.advance(0.9);
    PacketParser parser;
    CHECK(drain(robot, parser).size() == 6);
    CHECK(parser.stats().bad_checksums == 3);
  }
  SECTION("split packets leave in two chunks that reassemble") {
    SimRobotOptions o;
    o.faults.split_packets = true;
    SimRobot robot(o);
    open_session(robot);
    robot.advance(0.5);
    const auto chunks = robot.take_output();
    CHECK(chunks.size() == 10);
    PacketParser parser;
    int sips = 0;
    for (const Bytes& c : chunks) {
      CHECK(c.size() < 33);
      parser.feed(c);
      while (auto p = parser.next()) sips += decode_standard_sip(*p) ? 1 : 0;
    }
    CHECK(sips == 5);
  }
  SECTION("leading garbage before every packet") {
    SimRobotOptions o;
    o.faults.leading_garbage_bytes = 7;
    SimRobot robot(o);
    open_session(robot);
    robot.advance(1.0);
    PacketParser parser;
    CHECK(drain(robot, parser).size() == 10);
    CHECK(parser.stats().skipped_bytes >= 70);
  }
  SECTION("a stale open session streams SIPs and treats SYNC0 as PULSE until CLOSE") {
    SimRobotOptions o;
    o.faults.stale_open = true;
    SimRobot robot(o);
    CHECK(robot.session() == SimSession::kOpen);
    send(robot, encode_command(Command::kSync0));
    robot.advance(0.3);
    PacketParser parser;
    auto got = drain(robot, parser);
    REQUIRE(got.size() == 3);
    CHECK(got[0].type == kSipStopped);
    send(robot, encode_command(Command::kClose));
    send(robot, encode_command(Command::kSync0));
    got = drain(robot, parser);
    REQUIRE(got.size() == 1);
    CHECK(got[0].type == 0);
  }
  SECTION("a start near the X counter's end rolls over to 0") {
    SimRobotOptions o = stiff();
    o.start_pose.x_m = 0x7FC0 * 1.32 / 1000.0;
    SimRobot robot(o);
    open_session(robot);
    send(robot, encode_command(Command::kEnable, 1));
    send(robot, encode_command(Command::kVel, 300));
    robot.advance(1.0);
    PacketParser parser;
    const auto sips = drain(robot, parser);
    CHECK(decode_standard_sip(sips.front())->x_raw >= 0x7FC0);
    CHECK(decode_standard_sip(sips.back())->x_raw < 0x0100);
  }
  SECTION("a silent robot never answers") {
    SimRobotOptions o;
    o.faults.silent = true;
    SimRobot robot(o);
    send(robot, encode_command(Command::kSync0));
    robot.advance(1.0);
    CHECK_FALSE(robot.has_output());
  }
}

TEST_CASE("bad simulator options are refused, naming the field", "[pioneer][sim]") {
  SimRobotOptions o;
  o.identity.subclass = "p9xx";
  CHECK_THROWS_WITH(SimRobot(o), Catch::Contains("identity.subclass 'p9xx'"));
  o = {};
  o.sip_cycle_s = 0;
  CHECK_THROWS_WITH(SimRobot(o), Catch::Contains("sip_cycle_s"));
  o = {};
  o.encoder.scale = -1;
  CHECK_THROWS_AS(SimRobot(o), mvnav::ConfigError);
  SimRobot robot;
  CHECK_THROWS_AS(robot.advance(-1), mvnav::ConfigError);
}
