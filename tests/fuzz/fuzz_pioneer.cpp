// libFuzzer target: bytes from a Pioneer 2 serial line (any bytes) through
//  1. PacketParser and every decoder (identity, standard SIP, command arguments), with the
//     encode/decode round trips the simulator relies on, and SipOdometry;
//  2. PioneerDriver over a fake serial port replaying the bytes as the robot's replies
//     (either for the whole session, or after a correct handshake);
//  3. SimRobot receiving the same bytes as host commands.
// Input: one mode byte, then chunks [length byte][bytes], one chunk per port read.
#include "fake_serial_port.hpp"

#include "mvnav/error.hpp"
#include "mvnav/pioneer/driver.hpp"
#include "mvnav/pioneer/protocol.hpp"
#include "mvnav/pioneer/sim_robot.hpp"
#include "mvnav/pioneer/sip.hpp"

#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>
#include <string>
#include <vector>

using namespace mvnav::pioneer;
using namespace std::chrono_literals;

namespace {

using Chunks = std::vector<Bytes>;

Chunks split_chunks(std::span<const std::uint8_t> in) {
  Chunks chunks;
  std::size_t i = 0;
  while (i < in.size()) {
    const std::size_t n = std::min<std::size_t>(in[i], in.size() - i - 1);
    chunks.emplace_back(in.begin() + static_cast<std::ptrdiff_t>(i + 1),
                        in.begin() + static_cast<std::ptrdiff_t>(i + 1 + n));
    i += 1 + n;
  }
  return chunks;
}

void require(bool ok) {
  if (!ok) std::abort();
}

void decode_everything(const Chunks& chunks) {
  PacketParser parser;
  SipOdometry odometry;
  for (const Bytes& chunk : chunks) {
    parser.feed(chunk);
    while (auto packet = parser.next()) {
      // What the parser returns, encoded again, parses back to itself.
      if (packet->data.size() <= static_cast<std::size_t>(kMaxByteCount - 3)) {
        PacketParser again;
        again.feed(encode(*packet));
        const auto back = again.next();
        require(back && *back == *packet);
      }
      (void)int_argument(*packet);
      (void)string_argument(*packet);
      if (const auto id = decode_identity(*packet)) (void)params_for_subclass(id->subclass);
      if (const auto sip = decode_standard_sip(*packet)) {
        // The simulator's encoder writes exactly what the decoder read.
        const auto back = decode_standard_sip(standard_sip_packet(*sip));
        require(back && *back == *sip);
        (void)odometry.update(*sip);
      }
    }
  }
}

// A robot that gets through the handshake correctly, then sends the fuzzed bytes.
void script_handshake(mvnav::test::FakeSerialPort& port, const std::string& subclass, const Chunks& chunks) {
  port.on_packet = [subclass, chunks, sent = false](mvnav::test::FakeSerialPort& p, const Packet& packet) mutable {
    const std::size_t n = p.writes().size();
    if ((packet.type == 0 || packet.type == 1) && n <= 2) p.push(Packet{packet.type, {}});
    if (packet.type == 2 && n == 3) p.push(identity_packet({"Fuzz", "Pioneer", subclass}));
    if (packet.type == 1 && n == 4 && !sent) {
      p.push(standard_sip_packet(StandardSip{}));
      for (const Bytes& c : chunks) p.push(c);
      sent = true;
    }
  };
}

void drive_session(std::uint8_t mode, const Chunks& chunks) {
  static constexpr std::array<const char*, 4> kSubclasses = {"p2at", "p2at8", "p2at8+", "p9xx"};
  mvnav::test::FakeSerialPort port("/dev/fuzz");
  const std::string subclass = kSubclasses[(mode >> 1) & 3];
  if (mode & 1) {
    script_handshake(port, subclass, chunks);
  } else {
    for (const Bytes& c : chunks) port.push(c);
  }
  DriverOptions options;
  options.clock = port.clock();
  if (mode & 8) options.params = RobotParams{};  // lets an unknown subclass connect
  try {
    PioneerDriver driver(port, options);
    driver.connect();
    driver.enable_motors();
    (void)driver.wait_for_motors(true, 300ms);
    const double v_m_s = static_cast<double>(static_cast<std::int8_t>(mode)) * 0.02;
    driver.set_velocity(v_m_s, -v_m_s);
    driver.set_wheel_velocities(v_m_s, 2 * v_m_s);
    for (int i = 0; i < 16 && port.queued() > 0; ++i) (void)driver.poll(100ms);
    (void)driver.session_time_s();
    (void)driver.stats();
    driver.stop();
    (void)driver.wait_until_stopped(300ms);
    driver.reset_odometry();
    driver.emergency_stop();
    driver.close();
  } catch (const mvnav::Error&) {
    // Timeouts, a lost link, a robot reset or an unknown subclass: all reported as errors.
  }
}

void feed_simulator(const Chunks& chunks) {
  SimRobot robot;
  for (const Bytes& c : chunks) {
    robot.receive(c);
    robot.advance(0.05);
    (void)robot.take_output();
  }
  robot.advance(2.5);  // past the watchdog
  (void)robot.take_output();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const Chunks chunks = split_chunks(std::span<const std::uint8_t>(data + 1, size - 1));
  decode_everything(chunks);
  drive_session(data[0], chunks);
  feed_simulator(chunks);
  return 0;
}
