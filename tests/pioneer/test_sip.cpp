// The SYNC2 identity, the standard SIP decoded by its byte count, the subclass factor
// table, and the accumulation of wrapping X/Y/heading counters (pioneer-protocol.md §6, §7).
#include "catch.hpp"

#include "mvnav/pioneer/sip.hpp"

#include <cmath>
#include <numbers>
#include <sstream>
#include <string>

using namespace mvnav::pioneer;

namespace {

Bytes hex(const std::string& text) {
  std::istringstream in(text);
  Bytes out;
  std::string b;
  while (in >> b) out.push_back(static_cast<std::uint8_t>(std::stoul(b, nullptr, 16)));
  return out;
}

Packet parse_one(const Bytes& b) {
  PacketParser parser;
  parser.feed(b);
  auto p = parser.next();
  REQUIRE(p);
  REQUIRE_FALSE(parser.next());
  return *p;
}

const char* const kExampleSip =
    "FA FB 1E 33 E8 03 00 00 00 04 64 00 64 00 80 00 00 00 00 01 00 00 01 03 F4 01 00 00 00 00 00 42 25";
const char* const kSync2Reply =
    "FA FB 17 02 4D 79 50 32 41 54 00 50 69 6F 6E 65 65 72 00 70 32 61 74 00 6A C0";

StandardSip sip_at(int x, int y, int th) {
  StandardSip s;
  s.x_raw = static_cast<std::uint16_t>(x & 0x7FFF);
  s.y_raw = static_cast<std::uint16_t>(y & 0x7FFF);
  s.heading_raw = static_cast<std::int16_t>(th);
  return s;
}

}  // namespace

TEST_CASE("the spec's example SIP decodes field by field", "[pioneer][sip]") {
  const Packet p = parse_one(hex(kExampleSip));
  const auto s = decode_standard_sip(p);
  REQUIRE(s);
  CHECK(s->moving);
  CHECK(s->x_raw == 1000);
  CHECK(s->y_raw == 0);
  CHECK(s->heading_raw == 1024);
  CHECK(s->left_vel_raw == 100);
  CHECK(s->right_vel_raw == 100);
  CHECK(s->battery_dv == 128);
  CHECK(s->stall_lo == 0);
  CHECK(s->stall_hi == 0);
  CHECK(s->control_raw == 0);
  CHECK(s->flags == 1);
  CHECK(s->motors_enabled());
  CHECK(s->compass == 0);
  REQUIRE(s->sonar.size() == 1);
  CHECK(s->sonar[0] == SonarReading{3, 500});
  CHECK(s->tail == Bytes(5, 0));

  // In SI units with the p2at factors: X = 1000 x 1.32 mm, heading 1024 / 4096 turn.
  SipOdometry odo(*params_for_subclass("p2at"));
  const RobotState& st = odo.update(*s);
  CHECK(st.pose.x_m == Approx(1.32));
  CHECK(st.pose.y_m == Approx(0.0).margin(1e-12));
  CHECK(st.pose.yaw_rad == Approx(std::numbers::pi / 2).epsilon(1e-6));
  CHECK(st.vel_m_s == Approx(0.1));
  CHECK(st.rot_vel_rad_s == Approx(0.0).margin(1e-12));
  CHECK(st.battery_v == Approx(12.8));
  CHECK(st.motors_enabled);
  CHECK(st.moving);
  CHECK(st.sonar[0].range * odo.params().range_conv_mm == Approx(134.0));

  // And it encodes back to the same bytes.
  CHECK(encode(standard_sip_packet(*s)) == hex(kExampleSip));
}

TEST_CASE("the spec's SYNC2 reply decodes to name, class and subclass", "[pioneer][sip]") {
  const Packet p = parse_one(hex(kSync2Reply));
  const auto id = decode_identity(p);
  REQUIRE(id);
  CHECK(id->name == "MyP2AT");
  CHECK(id->robot_class == "Pioneer");
  CHECK(id->subclass == "p2at");
  CHECK(encode(identity_packet(*id)) == hex(kSync2Reply));
  // A final NUL missing is tolerated; fewer than three strings is not an identity.
  CHECK(decode_identity(Packet{2, {'a', 0, 'b', 0, 'c'}}) == Identity{"a", "b", "c"});
  CHECK_FALSE(decode_identity(Packet{2, {'a', 0, 'b', 0}}));
  CHECK_FALSE(decode_identity(Packet{1, {'a', 0, 'b', 0, 'c', 0}}));
}

TEST_CASE("a SIP is read only as far as its byte count says", "[pioneer][sip]") {
  const Packet full = parse_one(hex(kExampleSip));
  SECTION("too short for the fixed part") {
    Packet p = full;
    p.data.resize(18);
    CHECK_FALSE(decode_standard_sip(p));
  }
  SECTION("the sonar count announces more readings than there are bytes") {
    Packet p = full;
    p.data.resize(21);  // the fixed part and 2 of the 3 bytes of reading #1
    CHECK_FALSE(decode_standard_sip(p));
  }
  SECTION("ending right after the sonar readings is fine (no tail)") {
    Packet p = full;
    p.data.resize(22);
    const auto s = decode_standard_sip(p);
    REQUIRE(s);
    CHECK(s->tail.empty());
    CHECK(s->sonar.size() == 1);
  }
  SECTION("ARCOS extension bytes after DIGOUT are kept, not misread") {
    Packet p = full;
    for (std::uint8_t b : {std::uint8_t{0x10}, std::uint8_t{0x20}, std::uint8_t{0x30}}) p.data.push_back(b);
    const auto s = decode_standard_sip(p);
    REQUIRE(s);
    CHECK(s->tail.size() == 8);
    CHECK(s->tail.back() == 0x30);
  }
  SECTION("not a SIP type") {
    Packet p = full;
    p.type = 0x20;
    CHECK_FALSE(decode_standard_sip(p));
  }
  SECTION("the X/Y high bit is not part of the counter") {
    Packet p = full;
    p.data[1] |= 0x80;  // XPOS 0x83E8
    const auto s = decode_standard_sip(p);
    REQUIRE(s);
    CHECK(s->x_raw == 1000);
  }
}

TEST_CASE("stall and bumper bits", "[pioneer][sip]") {
  StandardSip s;
  s.stall_lo = 0x05;  // left stall + rear bumper 2
  s.stall_hi = 0x02;  // front bumper 1
  CHECK(s.left_stalled());
  CHECK_FALSE(s.right_stalled());
  CHECK(s.rear_bumpers() == 2);
  CHECK(s.front_bumpers() == 1);
}

TEST_CASE("conversion factors come from the subclass (spec §7)", "[pioneer][sip]") {
  const auto p2at = params_for_subclass("p2at");
  REQUIRE(p2at);
  CHECK(p2at->dist_conv_mm == 1.32);
  CHECK(p2at->range_conv_mm == 0.268);
  CHECK(p2at->angle_conv_rad == Approx(2 * std::numbers::pi / 4096).epsilon(1e-9));
  const auto p2at8 = params_for_subclass("P2AT8");  // case-insensitive, as ARIA
  REQUIRE(p2at8);
  CHECK(p2at8->dist_conv_mm == 1.32);
  CHECK(p2at8->range_conv_mm == 1.0);
  const auto plus = params_for_subclass("p2at8+");
  REQUIRE(plus);
  CHECK(plus->dist_conv_mm == 0.465);
  CHECK(plus->diff_conv_rad_per_mm == 0.0034);
  CHECK_FALSE(params_for_subclass("p3dx"));
  CHECK_FALSE(params_for_subclass(""));
}

TEST_CASE("X/Y rollover at 0x8000 and heading wrap keep the pose continuous", "[pioneer][sip]") {
  const RobotParams params = *params_for_subclass("p2at");
  SECTION("forward across the 15-bit rollover") {
    SipOdometry odo(params);
    const int start = 0x7F00;
    for (int i = 0; i <= 10; ++i) odo.update(sip_at(start + 60 * i, 0, 0));  // 60 units = 79.2 mm per SIP
    CHECK(odo.state().pose.x_m == Approx((start + 600) * 1.32 / 1000.0));
    CHECK(odo.state().distance_m == Approx(600 * 1.32 / 1000.0));
  }
  SECTION("backward across zero") {
    SipOdometry odo(params);
    for (int i = 0; i <= 10; ++i) odo.update(sip_at(200 - 60 * i, 100 - 30 * i, 0));
    CHECK(odo.state().pose.x_m == Approx((200 - 600) * 1.32 / 1000.0));
    CHECK(odo.state().pose.y_m == Approx((100 - 300) * 1.32 / 1000.0));
  }
  SECTION("heading across +-2048 (signed firmware) and 4095/0 (unsigned firmware)") {
    SipOdometry a(params);
    a.update(sip_at(0, 0, 2000));
    a.update(sip_at(0, 0, -2000));  // +96 units, not -4000
    CHECK(a.state().pose.yaw_rad == Approx(mvnav::wrap_angle_rad(2096 * params.angle_conv_rad)));
    SipOdometry b(params);
    b.update(sip_at(0, 0, 4090));
    b.update(sip_at(0, 0, 10));  // +16 units
    CHECK(b.state().pose.yaw_rad == Approx(mvnav::wrap_angle_rad(4106 * params.angle_conv_rad)));
  }
  SECTION("reset starts again from the absolute values") {
    SipOdometry odo(params);
    odo.update(sip_at(100, 0, 0));
    odo.update(sip_at(200, 0, 0));
    odo.reset();
    odo.update(sip_at(0, 0, 0));
    CHECK(odo.state().pose.x_m == 0.0);
    CHECK(odo.state().sip_count == 1);
  }
  SECTION("wheel speeds give the turn rate through DiffConvFactor") {
    SipOdometry odo(params);
    StandardSip s = sip_at(0, 0, 0);
    s.left_vel_raw = -51;
    s.right_vel_raw = 51;
    odo.update(s);
    CHECK(odo.state().rot_vel_rad_s == Approx(51 * 0.0034));
    CHECK(odo.state().vel_m_s == Approx(0.0).margin(1e-12));
  }
}
