// Pioneer packet framing against the byte-exact worked packets of pioneer-protocol.md §3,
// sign-magnitude and string arguments, and the resynchronising stream parser.
#include "catch.hpp"

#include "mvnav/error.hpp"
#include "mvnav/pioneer/protocol.hpp"

#include <random>
#include <sstream>
#include <string>
#include <vector>

using namespace mvnav::pioneer;

namespace {

Bytes hex(const std::string& text) {
  std::istringstream in(text);
  Bytes out;
  std::string b;
  while (in >> b) out.push_back(static_cast<std::uint8_t>(std::stoul(b, nullptr, 16)));
  return out;
}

}  // namespace

TEST_CASE("every client packet of the spec's worked-packet table, byte for byte", "[pioneer][protocol]") {
  struct Row {
    const char* what;
    Bytes got;
    const char* spec;
  };
  const std::vector<Row> rows = {
      {"SYNC0 / PULSE", encode_command(Command::kSync0), "FA FB 03 00 00 00"},
      {"PULSE", encode_command(Command::kPulse), "FA FB 03 00 00 00"},
      {"SYNC1 / OPEN", encode_command(Command::kOpen), "FA FB 03 01 00 01"},
      {"SYNC2 / CLOSE", encode_command(Command::kClose), "FA FB 03 02 00 02"},
      {"OPEN int 1", encode_command(Command::kOpen, 1), "FA FB 06 01 3B 01 00 02 3B"},
      {"CLOSE int 1", encode_command(Command::kClose, 1), "FA FB 06 02 3B 01 00 03 3B"},
      {"ENABLE 1", encode_command(Command::kEnable, 1), "FA FB 06 04 3B 01 00 05 3B"},
      {"ENABLE 0", encode_command(Command::kEnable, 0), "FA FB 06 04 3B 00 00 04 3B"},
      {"VEL 200", encode_command(Command::kVel, 200), "FA FB 06 0B 3B C8 00 D3 3B"},
      {"VEL -200", encode_command(Command::kVel, -200), "FA FB 06 0B 1B C8 00 D3 1B"},
      {"VEL 0", encode_command(Command::kVel, 0), "FA FB 06 0B 3B 00 00 0B 3B"},
      {"RVEL -10", encode_command(Command::kRVel, -10), "FA FB 06 15 1B 0A 00 1F 1B"},
      {"RVEL 10", encode_command(Command::kRVel, 10), "FA FB 06 15 3B 0A 00 1F 3B"},
      {"RVEL 0", encode_command(Command::kRVel, 0), "FA FB 06 15 3B 00 00 15 3B"},
      {"STOP", encode_command(Command::kStop), "FA FB 03 1D 00 1D"},
      {"E_STOP", encode_command(Command::kEStop), "FA FB 03 37 00 37"},
      {"SONAR 0", encode_command(Command::kSonar, 0), "FA FB 06 1C 3B 00 00 1C 3B"},
      {"SONAR 1", encode_command(Command::kSonar, 1), "FA FB 06 1C 3B 01 00 1D 3B"},
      {"SETO", encode_command(Command::kSetO), "FA FB 03 07 00 07"},
      {"SETV 400", encode_command(Command::kSetV, 400), "FA FB 06 06 3B 90 01 96 3C"},
      {"SETA -300", encode_command(Command::kSetA, -300), "FA FB 06 05 1B 2C 01 31 1C"},
      {"CONFIG 1", encode_command(Command::kConfig, 1), "FA FB 06 12 3B 01 00 13 3B"},
      {"VEL2 L=+10 R=-5", encode_command(Command::kVel2, vel2_argument(10, -5)), "FA FB 06 20 3B FB 0A 1B 45"},
      {"SAY \"ab\"", encode_command(Command::kSay, "ab"), "FA FB 07 0F 2B 02 61 62 11 EE"},
  };
  for (const Row& r : rows) {
    INFO(r.what << ": got " << to_hex(r.got));
    CHECK(r.got == hex(r.spec));
  }
}

TEST_CASE("the checksum: big-endian word sum, odd byte XORed into the low byte", "[pioneer][protocol]") {
  const Bytes one{0x1D};
  CHECK(checksum(one) == 0x001D);  // a 1-byte command c has checksum 00 c
  const Bytes say{0x0F, 0x2B, 0x02, 0x61, 0x62};
  CHECK(checksum(say) == ((0x0F2B + 0x0261) ^ 0x62));
  const Bytes wrap{0xFF, 0xFF, 0x00, 0x02};  // 0xFFFF + 0x0002 keeps 16 bits
  CHECK(checksum(wrap) == 0x0001);
  CHECK(checksum({}) == 0);
}

TEST_CASE("sign-magnitude integer and string arguments decode back", "[pioneer][protocol]") {
  for (int v : {0, 1, -1, 200, -200, 255, 256, -300, 32767, -32767}) {
    const Bytes b = encode_command(Command::kVel, v);
    PacketParser parser;
    parser.feed(b);
    const auto p = parser.next();
    REQUIRE(p);
    CHECK(p->type == 11);
    CHECK(int_argument(*p) == v);
  }
  // Not two's complement: -1 is 1B 01 00, not 3B FF FF.
  CHECK(encode_command(Command::kVel, -1) == hex("FA FB 06 0B 1B 01 00 0C 1B"));
  CHECK_THROWS_AS(encode_command(Command::kVel, 32768), mvnav::ConfigError);
  CHECK_THROWS_AS(encode_command(Command::kSay, std::string(201, 'x')), mvnav::ConfigError);
  CHECK_THROWS_AS(encode(Packet{1, Bytes(253, 0)}), mvnav::ConfigError);
  CHECK_NOTHROW(encode(Packet{1, Bytes(252, 0)}));

  CHECK(string_argument(Packet{15, {0x2B, 0x02, 'a', 'b'}}) == "ab");
  CHECK(string_argument(Packet{15, {0x2B, 0x02, 'a', 'b', 0}}) == "ab");  // ARIA's trailing NUL: trust L
  CHECK_FALSE(string_argument(Packet{15, {0x2B, 0x03, 'a', 'b'}}));       // shorter than L
  CHECK_FALSE(int_argument(Packet{4, {}}));                              // no argument
  CHECK_FALSE(int_argument(Packet{4, {0x2B, 1, 0}}));                    // a string, not an int
}

TEST_CASE("VEL2 packs left high, right low, and the robot splits it back", "[pioneer][protocol]") {
  for (int left = -128; left <= 127; left += 5) {
    for (int right = -128; right <= 127; right += 7) {
      const int arg = vel2_argument(left, right);
      CHECK(arg >= -32768);
      CHECK(arg <= 32767);
      const Vel2Units u = split_vel2_argument(arg);
      CHECK(u.left == left);
      CHECK(u.right == right);
    }
  }
  // A negative left wheel makes the word negative: sent as 0x1B + magnitude (spec §5).
  const Bytes b = encode_command(Command::kVel2, vel2_argument(-1, 0));
  CHECK(b[4] == kArgNegative);
  CHECK_THROWS_AS(vel2_argument(128, 0), mvnav::ConfigError);
}

TEST_CASE("the parser reassembles a packet split at every possible byte", "[pioneer][protocol]") {
  const Bytes sip = hex("FA FB 1E 33 E8 03 00 00 00 04 64 00 64 00 80 00 00 00 00 01 00 00 01 03 F4 01 00 00 00 00 00 42 25");
  for (std::size_t cut = 1; cut < sip.size(); ++cut) {
    PacketParser parser;
    parser.feed(std::span(sip).first(cut));
    CHECK_FALSE(parser.next());
    parser.feed(std::span(sip).subspan(cut));
    const auto p = parser.next();
    REQUIRE(p);
    CHECK(p->type == 0x33);
    CHECK(p->data.size() == 0x1E - 3);
    CHECK(parser.stats().skipped_bytes == 0);
  }
}

TEST_CASE("the parser skips garbage, bad checksums and false headers, and counts them", "[pioneer][protocol]") {
  const Bytes stop = encode_command(Command::kStop);
  SECTION("garbage before a header") {
    PacketParser parser;
    parser.feed(hex("00 13 FA 7F FB FB"));
    parser.feed(stop);
    const auto p = parser.next();
    REQUIRE(p);
    CHECK(p->type == 0x1D);
    CHECK(parser.stats().skipped_bytes == 6);
  }
  SECTION("a bad checksum is dropped, the next packet is still found") {
    Bytes bad = encode_command(Command::kVel, 200);
    bad.back() ^= 0x01;
    PacketParser parser;
    parser.feed(bad);
    parser.feed(stop);
    const auto p = parser.next();
    REQUIRE(p);
    CHECK(p->type == 0x1D);
    CHECK_FALSE(parser.next());
    CHECK(parser.stats().bad_checksums == 1);
    CHECK(parser.stats().packets == 1);
  }
  SECTION("a false header whose count swallows the real packet's start") {
    // FA FB 08 claims 8 bytes that overlap the real packet; its checksum fails and the
    // hunt resumes one byte later, inside the swallowed bytes.
    PacketParser parser;
    parser.feed(hex("FA FB 08"));
    parser.feed(stop);
    parser.feed(hex("00 00 00 00 00"));
    const auto p = parser.next();
    REQUIRE(p);
    CHECK(p->type == 0x1D);
    CHECK(parser.stats().bad_checksums == 1);
  }
  SECTION("an impossible byte count") {
    PacketParser parser;
    parser.feed(hex("FA FB 02"));
    parser.feed(stop);
    const auto p = parser.next();
    REQUIRE(p);
    CHECK(p->type == 0x1D);
    CHECK(parser.stats().bad_counts == 1);
  }
}

TEST_CASE("the parser recovers every packet from a randomly chopped, garbage-laced stream", "[pioneer][protocol]") {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> byte(0, 255);
  std::vector<Packet> sent;
  Bytes stream;
  for (int i = 0; i < 300; ++i) {
    Packet p{static_cast<std::uint8_t>(byte(rng)), {}};
    const int n = byte(rng) % 40;
    for (int k = 0; k < n; ++k) p.data.push_back(static_cast<std::uint8_t>(byte(rng)));
    const int garbage = byte(rng) % 6;
    for (int k = 0; k < garbage; ++k) stream.push_back(static_cast<std::uint8_t>(byte(rng) & 0x7F));  // never FA
    const Bytes b = encode(p);
    stream.insert(stream.end(), b.begin(), b.end());
    sent.push_back(p);
  }
  PacketParser parser;
  std::vector<Packet> got;
  std::size_t at = 0;
  while (at < stream.size()) {
    const std::size_t n = std::min<std::size_t>(stream.size() - at, 1 + static_cast<std::size_t>(byte(rng) % 50));
    parser.feed(std::span(stream).subspan(at, n));
    at += n;
    while (auto p = parser.next()) got.push_back(*p);
  }
  CHECK(got == sent);
  CHECK(parser.stats().bad_checksums == 0);
}
