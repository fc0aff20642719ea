#pragma once
/// @file serial_port.hpp  The narrow byte-stream seam the Pioneer driver talks through, and
/// its POSIX termios implementation (raw 8N1, no flow control, 9600 baud by default).
///
/// Tests substitute a fake (tests/support/fake_serial_port.hpp) or the in-process simulated
/// robot (sim_robot.hpp); real robots and the pty simulator use PosixSerialPort.
#include "mvnav/error.hpp"
#include "mvnav/export.hpp"

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

namespace mvnav::pioneer {

/// A serial device that cannot be opened, configured, read or written, or that went away.
/// The message names the device.
class MVNAV_API SerialError : public mvnav::IoError {
 public:
  using mvnav::IoError::IoError;
};

/// The robot did not answer in time (handshake, SIP stream stopped). Names the device.
class MVNAV_API TimeoutError : public SerialError {
 public:
  using SerialError::SerialError;
};

/// A bidirectional byte stream with a read timeout.
///
/// Thread-safety: none; one owner drives both directions.
class MVNAV_API SerialPort {
 public:
  virtual ~SerialPort() = default;
  /// Writes all bytes (or throws SerialError naming the device).
  virtual void write(std::span<const std::uint8_t> bytes) = 0;
  /// Reads what is available, waiting at most `timeout` for the first byte. Returns the
  /// number of bytes stored in `buffer` (0 = timeout). Throws SerialError if the device
  /// failed or disappeared.
  virtual std::size_t read(std::span<std::uint8_t> buffer, std::chrono::milliseconds timeout) = 0;
  /// Discards bytes received but not yet read.
  virtual void flush_input() = 0;
  /// The device name for messages ("/dev/ttyS0").
  [[nodiscard]] virtual std::string name() const = 0;
};

/// A tty opened raw: 8 data bits, no parity, 1 stop bit, no flow control, no echo, no
/// line editing (cfmakeraw), CLOCAL. Owns its file descriptor (move-only, closed by the
/// destructor). A pty accepts any baud rate.
class MVNAV_API PosixSerialPort final : public SerialPort {
 public:
  /// Opens and configures `device` at `baud` (one of 9600, 19200, 38400, 57600, 115200).
  /// Throws mvnav::ConfigError for another baud rate, SerialError naming the device and
  /// the system's reason if it cannot be opened or is not a terminal.
  explicit PosixSerialPort(std::string device, int baud = 9600);
  ~PosixSerialPort() override;
  PosixSerialPort(PosixSerialPort&& other) noexcept;
  PosixSerialPort& operator=(PosixSerialPort&& other) noexcept;
  PosixSerialPort(const PosixSerialPort&) = delete;
  PosixSerialPort& operator=(const PosixSerialPort&) = delete;

  void write(std::span<const std::uint8_t> bytes) override;
  std::size_t read(std::span<std::uint8_t> buffer, std::chrono::milliseconds timeout) override;
  void flush_input() override;
  [[nodiscard]] std::string name() const override { return device_; }
  [[nodiscard]] int baud() const noexcept { return baud_; }

 private:
  std::string device_;
  int baud_ = 9600;
  int fd_ = -1;
};

}  // namespace mvnav::pioneer
