// PosixSerialPort on a real pseudo-terminal: raw bytes both ways (no echo, no CR/LF
// translation), read timeouts, errors naming the device, and the far end disappearing.
#include "catch.hpp"

#include "mvnav/error.hpp"
#include "mvnav/pioneer/serial_port.hpp"

#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <unistd.h>

#include <chrono>
#include <string>
#include <vector>

using namespace mvnav::pioneer;
using namespace std::chrono_literals;

namespace {

struct Pty {
  int master = -1;
  std::string slave;
  Pty() {
    master = ::posix_openpt(O_RDWR | O_NOCTTY);
    REQUIRE(master >= 0);
    REQUIRE(::grantpt(master) == 0);
    REQUIRE(::unlockpt(master) == 0);
    slave = ::ptsname(master);
  }
  ~Pty() { close_master(); }
  void close_master() {
    if (master >= 0) ::close(master);
    master = -1;
  }
  std::vector<std::uint8_t> read_master(std::size_t want) {
    std::vector<std::uint8_t> out;
    while (out.size() < want) {
      pollfd p{master, POLLIN, 0};
      if (::poll(&p, 1, 1000) <= 0) break;
      std::uint8_t buf[256];
      const ssize_t n = ::read(master, buf, sizeof buf);
      if (n <= 0) break;
      out.insert(out.end(), buf, buf + n);
    }
    return out;
  }
};

}  // namespace

TEST_CASE("bytes pass through a pty raw, both ways", "[pioneer][serial]") {
  Pty pty;
  PosixSerialPort port(pty.slave, 9600);
  CHECK(port.name() == pty.slave);
  // Every byte value, including CR, LF, ^C, ^S, XON/XOFF and 0xFF: nothing translated or eaten.
  std::vector<std::uint8_t> all(256);
  for (int i = 0; i < 256; ++i) all[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(i);
  port.write(all);
  CHECK(pty.read_master(256) == all);
  REQUIRE(::write(pty.master, all.data(), all.size()) == 256);
  std::vector<std::uint8_t> got;
  std::uint8_t buf[300];
  while (got.size() < 256) {
    const std::size_t n = port.read(buf, 1000ms);
    if (n == 0) break;
    got.insert(got.end(), buf, buf + n);
  }
  CHECK(got == all);
  // Nothing echoed back to the robot side.
  pollfd p{pty.master, POLLIN, 0};
  CHECK(::poll(&p, 1, 50) == 0);
}

TEST_CASE("a read with nothing to read returns 0 after about the timeout", "[pioneer][serial]") {
  Pty pty;
  PosixSerialPort port(pty.slave);
  std::uint8_t buf[16];
  const auto t0 = std::chrono::steady_clock::now();
  CHECK(port.read(buf, 120ms) == 0);
  const auto dt = std::chrono::steady_clock::now() - t0;
  CHECK(dt >= 100ms);
  CHECK(dt < 1000ms);
}

TEST_CASE("the far end closing makes reads and writes fail, naming the device", "[pioneer][serial]") {
  Pty pty;
  PosixSerialPort port(pty.slave);
  const std::string name = pty.slave;
  pty.close_master();
  std::uint8_t buf[16];
  CHECK_THROWS_WITH(port.read(buf, 200ms), Catch::Contains(name) && Catch::Contains("disappeared"));
  const std::vector<std::uint8_t> stop{0xFA, 0xFB, 0x03, 0x1D, 0x00, 0x1D};
  CHECK_THROWS_WITH(port.write(stop), Catch::Contains(name));
}

TEST_CASE("bad devices and baud rates are refused clearly", "[pioneer][serial]") {
  CHECK_THROWS_WITH(PosixSerialPort("/dev/no-such-tty"),
                    Catch::Contains("'/dev/no-such-tty'") && Catch::Contains("No such file"));
  CHECK_THROWS_WITH(PosixSerialPort("/dev/null"), Catch::Contains("'/dev/null'") && Catch::Contains("not a terminal"));
  Pty pty;
  CHECK_THROWS_WITH(PosixSerialPort(pty.slave, 12345), Catch::Contains("baud rate 12345"));
  CHECK_THROWS_AS(PosixSerialPort(pty.slave, 12345), mvnav::ConfigError);
  CHECK_NOTHROW(PosixSerialPort(pty.slave, 115200));
  // Moving transfers the descriptor.
  PosixSerialPort a(pty.slave);
  PosixSerialPort b(std::move(a));
  CHECK(b.name() == pty.slave);
  b.write(std::vector<std::uint8_t>{0x42});
  CHECK(pty.read_master(1) == std::vector<std::uint8_t>{0x42});
}
