#include "mvnav/pioneer/driver.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

namespace mvnav::pioneer {
namespace {

using std::chrono::milliseconds;

double seconds(std::chrono::steady_clock::duration d) { return std::chrono::duration<double>(d).count(); }

milliseconds ceil_ms(std::chrono::steady_clock::duration d) {
  return std::max(milliseconds(0), std::chrono::ceil<milliseconds>(d));
}

}  // namespace

void DriverOptions::validate() const {
  const auto positive = [](milliseconds v, const char* field) {
    if (v.count() <= 0) throw ConfigError(fmt::format("DriverOptions.{}: expected a positive duration, got {} ms", field, v.count()));
  };
  positive(reply_timeout, "reply_timeout");
  positive(first_sip_timeout, "first_sip_timeout");
  positive(sip_timeout, "sip_timeout");
  positive(keepalive, "keepalive");
  if (keepalive > milliseconds(500))
    throw ConfigError(fmt::format("DriverOptions.keepalive: {} ms, at most 500 ms keeps the 2 s watchdog quiet",
                                  keepalive.count()));
  if (sync_attempts < 1) throw ConfigError(fmt::format("DriverOptions.sync_attempts: expected >= 1, got {}", sync_attempts));
  if (stale_recoveries < 0)
    throw ConfigError(fmt::format("DriverOptions.stale_recoveries: expected >= 0, got {}", stale_recoveries));
}

PioneerDriver::PioneerDriver(SerialPort& port, DriverOptions options) : port_(port), options_(std::move(options)) {
  options_.validate();
}

PioneerDriver::~PioneerDriver() {
  if (!open_) return;
  try {
    stop();
    close();
  } catch (...) {
    // Best effort only; the robot's watchdog stops it within 2 s anyway.
  }
}

PioneerDriver::Clock::time_point PioneerDriver::now() const { return options_.clock ? options_.clock() : Clock::now(); }

void PioneerDriver::send(const Bytes& packet) {
  ++stats_.commands;
  port_.write(packet);
  last_send_ = now();
}

milliseconds PioneerDriver::interruptible_wait(milliseconds wait) const {
  if (options_.interrupt == nullptr) return wait;
  if (options_.interrupt->load())
    throw Interrupted(fmt::format("Pioneer on '{}': interrupted before the session was ready", port_.name()));
  return std::min(wait, milliseconds(50));
}

std::optional<Packet> PioneerDriver::wait_packet(Clock::time_point deadline) {
  std::array<std::uint8_t, 256> buffer{};
  while (true) {
    if (auto p = parser_.next()) return p;
    const Clock::time_point t = now();
    if (t >= deadline) return std::nullopt;
    const std::size_t n = port_.read(buffer, interruptible_wait(ceil_ms(deadline - t)));
    parser_.feed(std::span<const std::uint8_t>(buffer.data(), n));
  }
}

void PioneerDriver::discard_input_for(milliseconds span) {
  const Clock::time_point deadline = now() + span;
  while (wait_packet(deadline)) {
  }
  port_.flush_input();
  parser_.clear();
}

const Identity& PioneerDriver::connect() {
  if (open_) throw ConfigError(fmt::format("Pioneer on '{}': connect() called on an open session", port_.name()));
  parser_.clear();
  port_.flush_input();
  int silent = 0;
  int recoveries = 0;
  int step = 0;
  std::optional<Identity> identity;
  while (!identity) {
    send(encode_command(static_cast<Command>(step)));
    const std::optional<Packet> reply = wait_packet(now() + options_.reply_timeout);
    if (!reply) {
      if (++silent >= options_.sync_attempts)
        throw TimeoutError(fmt::format(
            "Pioneer on '{}': no reply to SYNC{} after {} tries of {:.1f} s (is the robot on, the cable connected "
            "and the baud rate right?)",
            port_.name(), step, silent, seconds(options_.reply_timeout)));
      ++stats_.sync_retries;
      step = 0;
      continue;
    }
    if (reply->type <= 2 && reply->type == step) {
      if (step < 2) {
        ++step;
        continue;
      }
      identity = decode_identity(*reply);
      if (!identity) {
        ++stats_.sync_retries;
        step = 0;
      }
      continue;
    }
    if (reply->type <= 2) {  // an out-of-order sync echo: start again
      ++stats_.sync_retries;
      step = 0;
      continue;
    }
    // Anything else (SIPs, CONFIG packets...) means the robot is still open from an
    // earlier client: close that session, let the stream die out, start again (spec §4.3).
    if (recoveries++ >= options_.stale_recoveries)
      throw SerialError(fmt::format(
          "Pioneer on '{}': the robot keeps sending packets of type 0x{:02X} after {} CLOSE attempts", port_.name(),
          reply->type, options_.stale_recoveries));
    ++stats_.stale_sessions_closed;
    send(encode_command(Command::kClose));
    discard_input_for(milliseconds(300));
    step = 0;
  }
  identity_ = *identity;
  if (options_.params) {
    odometry_ = SipOdometry(*options_.params);
  } else if (auto p = params_for_subclass(identity_.subclass)) {
    odometry_ = SipOdometry(*p);
  } else {
    send(encode_command(Command::kClose));
    throw FormatError(fmt::format("Pioneer on '{}': robot '{}' reports class '{}' subclass '{}', whose conversion "
                                  "factors are not known (known: {})",
                                  port_.name(), identity_.name, identity_.robot_class, identity_.subclass,
                                  known_subclasses()));
  }
  send(encode_command(Command::kOpen));
  send(encode_command(Command::kPulse));
  const Clock::time_point deadline = now() + options_.first_sip_timeout;
  bool got_sip = false;
  while (!got_sip) {
    const std::optional<Packet> p = wait_packet(deadline);
    if (!p) break;
    got_sip = handle(*p);
  }
  if (!got_sip) {
    try {
      send(encode_command(Command::kClose));
    } catch (const Error&) {
    }
    throw TimeoutError(fmt::format("Pioneer on '{}': robot '{}' answered the handshake but sent no SIP within {:.1f} s "
                                   "of OPEN",
                                   port_.name(), identity_.name, seconds(options_.first_sip_timeout)));
  }
  open_ = true;
  session_start_ = now();
  return identity_;
}

bool PioneerDriver::handle(const Packet& packet) {
  if (is_reset_packet(packet.type)) {
    open_ = false;
    throw SerialError(fmt::format("Pioneer on '{}': the robot's controller reset (packet type 0x{:02X}); session lost",
                                  port_.name(), packet.type));
  }
  if (!is_standard_sip(packet.type)) {
    ++stats_.other_packets;
    return false;
  }
  const std::optional<StandardSip> sip = decode_standard_sip(packet);
  if (!sip) {
    ++stats_.bad_sips;
    return false;
  }
  last_sip_ = *sip;
  odometry_.update(*sip);
  last_sip_time_ = now();
  ++stats_.sips;
  return true;
}

void PioneerDriver::require_open(const char* what) const {
  if (!open_) throw ConfigError(fmt::format("Pioneer on '{}': {} needs an open session (call connect())", port_.name(), what));
}

void PioneerDriver::keepalive() {
  if (open_ && now() - last_send_ >= options_.keepalive) {
    ++stats_.pulses;
    send(encode_command(Command::kPulse));
  }
}

int PioneerDriver::poll(milliseconds wait) {
  require_open("poll()");
  std::array<std::uint8_t, 256> buffer{};
  const Clock::time_point deadline = now() + wait;
  int sips = 0;
  // The link counts as lost only when nothing is pending: SIPs queued while the caller
  // was busy are read first.
  const auto check_link = [this] {
    const Clock::duration silent = now() - last_sip_time_;
    if (silent > options_.sip_timeout)
      throw TimeoutError(fmt::format("Pioneer on '{}': no SIP from the robot for {:.1f} s (link lost)", port_.name(),
                                     seconds(silent)));
  };
  while (true) {
    keepalive();
    while (auto p = parser_.next())
      if (handle(*p)) ++sips;
    const Clock::time_point t = now();
    // Past the deadline (always so for poll(0)) only what is already pending is read: the
    // port is drained without waiting before the link-lost check.
    const bool due = t >= deadline;
    // Wake in time for the next PULSE and for the link-lost check.
    const Clock::time_point wake =
        std::min({deadline, last_send_ + options_.keepalive, last_sip_time_ + options_.sip_timeout + milliseconds(1)});
    const std::size_t n = port_.read(buffer, sips > 0 || due ? milliseconds(0) : ceil_ms(wake - t));
    if (n == 0) {
      if (sips > 0 || due) break;
      check_link();
    }
    parser_.feed(std::span<const std::uint8_t>(buffer.data(), n));
  }
  keepalive();
  if (sips == 0) check_link();
  return sips;
}

void PioneerDriver::enable_motors(bool on) {
  require_open("enable_motors()");
  send(encode_command(Command::kEnable, on ? 1 : 0));
}

bool PioneerDriver::wait_for_motors(bool enabled, milliseconds timeout) {
  require_open("wait_for_motors()");
  const Clock::time_point deadline = now() + timeout;
  const std::uint64_t first = stats_.sips;  // only SIPs sent after this call count
  while (true) {
    if (stats_.sips > first && state().motors_enabled == enabled) return true;
    const Clock::time_point t = now();
    if (t >= deadline) return false;
    poll(interruptible_wait(ceil_ms(deadline - t)));
  }
}

void PioneerDriver::set_velocity(double v_m_s, double w_rad_s) {
  require_open("set_velocity()");
  if (!std::isfinite(v_m_s) || !std::isfinite(w_rad_s))
    throw ConfigError(fmt::format("Pioneer velocity ({}, {}): expected finite numbers", v_m_s, w_rad_s));
  const RobotParams& p = params();
  const double v = std::clamp(v_m_s, -p.max_vel_m_s, p.max_vel_m_s);
  const double w = std::clamp(w_rad_s, -p.max_rot_vel_rad_s, p.max_rot_vel_rad_s);
  send(encode_command(Command::kVel, static_cast<int>(std::lround(v * 1000.0))));
  send(encode_command(Command::kRVel, static_cast<int>(std::lround(w * 180.0 / std::numbers::pi))));
}

void PioneerDriver::set_wheel_velocities(double left_m_s, double right_m_s) {
  require_open("set_wheel_velocities()");
  if (!std::isfinite(left_m_s) || !std::isfinite(right_m_s))
    throw ConfigError(fmt::format("Pioneer wheel velocities ({}, {}): expected finite numbers", left_m_s, right_m_s));
  const double div = params().vel2_divisor_mm_s;
  const auto units = [div](double v) {
    return static_cast<int>(std::clamp(std::lround(v * 1000.0 / div), -127L, 127L));
  };
  send(encode_command(Command::kVel2, vel2_argument(units(left_m_s), units(right_m_s))));
}

void PioneerDriver::stop() {
  require_open("stop()");
  send(encode_command(Command::kStop));
}

void PioneerDriver::emergency_stop() {
  require_open("emergency_stop()");
  send(encode_command(Command::kEStop));
}

bool PioneerDriver::try_stop() noexcept {
  try {
    send(encode_command(Command::kStop));
    return true;
  } catch (...) {
    return false;
  }
}

bool PioneerDriver::wait_until_stopped(milliseconds timeout) {
  require_open("wait_until_stopped()");
  const Clock::time_point deadline = now() + timeout;
  const std::uint64_t first = stats_.sips;
  while (true) {
    const StandardSip& s = last_sip_;
    if (stats_.sips > first && s.left_vel_raw == 0 && s.right_vel_raw == 0 && !s.moving) return true;
    const Clock::time_point t = now();
    if (t >= deadline) return false;
    poll(ceil_ms(deadline - t));
  }
}

void PioneerDriver::reset_odometry() {
  require_open("reset_odometry()");
  send(encode_command(Command::kSetO));
  odometry_.reset();
}

void PioneerDriver::close() {
  if (!open_) return;
  open_ = false;
  send(encode_command(Command::kStop));
  send(encode_command(Command::kClose));
}

DriverStats PioneerDriver::stats() const noexcept {
  DriverStats s = stats_;
  s.parser = parser_.stats();
  return s;
}

double PioneerDriver::session_time_s() const { return open_ ? seconds(now() - session_start_) : 0.0; }

}  // namespace mvnav::pioneer
