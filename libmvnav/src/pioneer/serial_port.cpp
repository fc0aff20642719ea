#include "mvnav/pioneer/serial_port.hpp"

#include <fmt/format.h>

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>
#include <utility>

namespace mvnav::pioneer {
namespace {

speed_t speed_for(int baud) {
  switch (baud) {
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    default:
      throw ConfigError(fmt::format("baud rate {}: expected one of 9600, 19200, 38400, 57600, 115200", baud));
  }
}

std::string errno_text(int err) { return std::strerror(err); }

}  // namespace

PosixSerialPort::PosixSerialPort(std::string device, int baud) : device_(std::move(device)), baud_(baud) {
  const speed_t speed = speed_for(baud);
  fd_ = ::open(device_.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) {
    const int err = errno;
    throw SerialError(fmt::format("serial port '{}': cannot open: {}", device_, errno_text(err)));
  }
  termios tio{};
  if (::tcgetattr(fd_, &tio) != 0) {
    const int err = errno;
    ::close(fd_);
    fd_ = -1;
    throw SerialError(fmt::format("serial port '{}': not a terminal device ({})", device_, errno_text(err)));
  }
  ::cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | PARENB | CRTSCTS);
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  if (::cfsetispeed(&tio, speed) != 0 || ::cfsetospeed(&tio, speed) != 0 || ::tcsetattr(fd_, TCSANOW, &tio) != 0) {
    const int err = errno;
    ::close(fd_);
    fd_ = -1;
    throw SerialError(fmt::format("serial port '{}': cannot set raw mode at {} baud: {}", device_, baud, errno_text(err)));
  }
  ::tcflush(fd_, TCIOFLUSH);
}

PosixSerialPort::~PosixSerialPort() {
  if (fd_ >= 0) ::close(fd_);
}

PosixSerialPort::PosixSerialPort(PosixSerialPort&& other) noexcept
    : device_(std::move(other.device_)), baud_(other.baud_), fd_(std::exchange(other.fd_, -1)) {}

PosixSerialPort& PosixSerialPort::operator=(PosixSerialPort&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    device_ = std::move(other.device_);
    baud_ = other.baud_;
    fd_ = std::exchange(other.fd_, -1);
  }
  return *this;
}

void PosixSerialPort::write(std::span<const std::uint8_t> bytes) {
  if (fd_ < 0) throw SerialError(fmt::format("serial port '{}': not open", device_));
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    const int err = errno;
    if (n < 0 && err == EINTR) continue;
    if (n < 0 && (err == EAGAIN || err == EWOULDBLOCK)) {
      pollfd p{fd_, POLLOUT, 0};
      const int r = ::poll(&p, 1, 1000);
      if (r == 0) throw SerialError(fmt::format("serial port '{}': write timed out after 1 s", device_));
      if (r < 0 && errno != EINTR)
        throw SerialError(fmt::format("serial port '{}': write failed: {}", device_, errno_text(errno)));
      if (r > 0 && (p.revents & (POLLERR | POLLHUP | POLLNVAL)) != 0)
        throw SerialError(fmt::format("serial port '{}': device disappeared (hang-up) while writing", device_));
      continue;
    }
    throw SerialError(fmt::format("serial port '{}': write failed: {}", device_,
                                  n == 0 ? std::string("no progress") : errno_text(err)));
  }
}

std::size_t PosixSerialPort::read(std::span<std::uint8_t> buffer, std::chrono::milliseconds timeout) {
  if (fd_ < 0) throw SerialError(fmt::format("serial port '{}': not open", device_));
  if (buffer.empty()) return 0;
  pollfd p{fd_, POLLIN, 0};
  int r = 0;
  do {
    r = ::poll(&p, 1, static_cast<int>(timeout.count() < 0 ? 0 : timeout.count()));
  } while (r < 0 && errno == EINTR);
  if (r < 0) throw SerialError(fmt::format("serial port '{}': poll failed: {}", device_, errno_text(errno)));
  if (r == 0) return 0;
  if ((p.revents & POLLIN) == 0 && (p.revents & (POLLERR | POLLHUP | POLLNVAL)) != 0)
    throw SerialError(fmt::format("serial port '{}': device disappeared (hang-up)", device_));
  while (true) {
    const ssize_t n = ::read(fd_, buffer.data(), buffer.size());
    if (n > 0) return static_cast<std::size_t>(n);
    const int err = errno;
    if (n < 0 && err == EINTR) continue;
    if (n < 0 && (err == EAGAIN || err == EWOULDBLOCK)) return 0;
    if (n == 0) throw SerialError(fmt::format("serial port '{}': device disappeared (end of file)", device_));
    throw SerialError(fmt::format("serial port '{}': read failed: {}", device_, errno_text(err)));
  }
}

void PosixSerialPort::flush_input() {
  if (fd_ >= 0) ::tcflush(fd_, TCIFLUSH);
}

}  // namespace mvnav::pioneer
