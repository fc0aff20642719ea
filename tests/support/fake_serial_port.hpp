#pragma once
// A scripted SerialPort for driver tests (spdlog's test_sink idea): records every byte the
// host writes (with the virtual time of the write), replays queued replies one chunk per
// read, runs on a virtual clock (a read with nothing queued advances the clock by its
// timeout, so "the robot never answers" takes no real time), and can disappear.
#include "mvnav/pioneer/protocol.hpp"
#include "mvnav/pioneer/serial_port.hpp"

#include <algorithm>
#include <chrono>
#include <deque>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace mvnav::test {

class FakeSerialPort final : public mvnav::pioneer::SerialPort {
 public:
  using Clock = std::chrono::steady_clock;
  using Bytes = mvnav::pioneer::Bytes;
  using Packet = mvnav::pioneer::Packet;

  struct Write {
    Clock::time_point time;
    Packet packet;
  };

  explicit FakeSerialPort(std::string name = "/dev/fake0") : name_(std::move(name)) {}

  /// Called for every complete packet the host writes; may queue replies with push().
  std::function<void(FakeSerialPort&, const Packet&)> on_packet;

  /// Queues bytes for the host; one read() returns at most one chunk.
  void push(Bytes chunk) { input_.push_back(std::move(chunk)); }
  void push(const Packet& p) { push(mvnav::pioneer::encode(p)); }
  /// Later reads and writes throw SerialError, as a device unplugged mid-run.
  void disappear() noexcept { gone_ = true; }
  void advance(std::chrono::milliseconds d) { now_ += d; }

  void write(std::span<const std::uint8_t> bytes) override {
    attempted_.insert(attempted_.end(), bytes.begin(), bytes.end());
    if (gone_) throw mvnav::pioneer::SerialError("serial port '" + name_ + "': write failed: Input/output error");
    parser_.feed(bytes);
    while (auto p = parser_.next()) {
      writes_.push_back({now_, *p});
      if (on_packet) on_packet(*this, *p);
    }
  }

  std::size_t read(std::span<std::uint8_t> buffer, std::chrono::milliseconds timeout) override {
    if (gone_) throw mvnav::pioneer::SerialError("serial port '" + name_ + "': device disappeared (hang-up)");
    if (input_.empty()) {
      now_ += timeout;
      if (on_idle) on_idle(*this);
      return 0;
    }
    Bytes& chunk = input_.front();
    const std::size_t n = std::min(buffer.size(), chunk.size());
    std::copy_n(chunk.begin(), n, buffer.begin());
    chunk.erase(chunk.begin(), chunk.begin() + static_cast<std::ptrdiff_t>(n));
    if (chunk.empty()) input_.pop_front();
    return n;
  }

  /// Called after a read timed out (the clock moved); may queue periodic packets.
  std::function<void(FakeSerialPort&)> on_idle;

  void flush_input() override {
    ++flushes_;
    input_.clear();
  }
  [[nodiscard]] std::string name() const override { return name_; }

  [[nodiscard]] Clock::time_point now() const { return now_; }
  [[nodiscard]] std::function<Clock::time_point()> clock() const {
    return [this] { return now_; };
  }
  /// Packets the host wrote successfully, with their times.
  [[nodiscard]] const std::vector<Write>& writes() const noexcept { return writes_; }
  /// Every byte the host tried to write, including writes that failed.
  [[nodiscard]] const Bytes& attempted() const noexcept { return attempted_; }
  [[nodiscard]] int flushes() const noexcept { return flushes_; }
  [[nodiscard]] std::size_t queued() const noexcept { return input_.size(); }

 private:
  std::string name_;
  Clock::time_point now_{};
  std::deque<Bytes> input_;
  std::vector<Write> writes_;
  Bytes attempted_;
  mvnav::pioneer::PacketParser parser_;
  bool gone_ = false;
  int flushes_ = 0;
};

}  // namespace mvnav::test
