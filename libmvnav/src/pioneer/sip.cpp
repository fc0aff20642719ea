#include "mvnav/pioneer/sip.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>

namespace mvnav::pioneer {
namespace {

std::uint16_t u16(const Bytes& d, std::size_t i) {
  return static_cast<std::uint16_t>(d[i] | (d[i + 1] << 8));
}
std::int16_t s16(const Bytes& d, std::size_t i) { return static_cast<std::int16_t>(u16(d, i)); }
void put16(Bytes& d, unsigned v) {
  d.push_back(static_cast<std::uint8_t>(v & 0xFFu));
  d.push_back(static_cast<std::uint8_t>((v >> 8) & 0xFFu));
}

// Data bytes of a standard SIP before the sonar readings (offsets 4..22 of the spec table).
constexpr std::size_t kFixedDataBytes = 19;

}  // namespace

std::optional<Identity> decode_identity(const Packet& packet) {
  if (packet.type != static_cast<std::uint8_t>(Command::kSync2)) return std::nullopt;
  std::vector<std::string> parts;
  std::string current;
  for (std::uint8_t b : packet.data) {
    if (b != 0) {
      current.push_back(static_cast<char>(b));
      continue;
    }
    parts.push_back(current);
    current.clear();
    if (parts.size() == 3) break;
  }
  if (parts.size() < 3 && !current.empty()) parts.push_back(current);  // last NUL missing
  if (parts.size() < 3) return std::nullopt;
  return Identity{parts[0], parts[1], parts[2]};
}

Packet identity_packet(const Identity& identity) {
  Packet p{static_cast<std::uint8_t>(Command::kSync2), {}};
  for (const std::string* s : {&identity.name, &identity.robot_class, &identity.subclass}) {
    for (char c : *s) p.data.push_back(static_cast<std::uint8_t>(c));
    p.data.push_back(0);
  }
  return p;
}

std::optional<RobotParams> params_for_subclass(std::string_view subclass) {
  std::string lower(subclass);
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](char c) { return static_cast<char>(std::tolower(static_cast<unsigned char>(c))); });
  RobotParams p;
  p.subclass = lower;
  if (lower == "p2at") return p;  // P2OS: the defaults of RobotParams are this row
  if (lower == "p2at8") {
    p.range_conv_mm = 1.0;
    return p;
  }
  if (lower == "p2at8+") {
    p.dist_conv_mm = 0.465;
    p.range_conv_mm = 1.0;
    return p;
  }
  return std::nullopt;
}

std::string known_subclasses() { return "p2at, p2at8, p2at8+"; }

std::optional<StandardSip> decode_standard_sip(const Packet& packet) {
  if (!is_standard_sip(packet.type)) return std::nullopt;
  const Bytes& d = packet.data;
  if (d.size() < kFixedDataBytes) return std::nullopt;
  StandardSip s;
  s.moving = packet.type == kSipMoving;
  s.x_raw = static_cast<std::uint16_t>(u16(d, 0) & 0x7FFFu);
  s.y_raw = static_cast<std::uint16_t>(u16(d, 2) & 0x7FFFu);
  s.heading_raw = s16(d, 4);
  s.left_vel_raw = s16(d, 6);
  s.right_vel_raw = s16(d, 8);
  s.battery_dv = d[10];
  s.stall_lo = d[11];
  s.stall_hi = d[12];
  s.control_raw = s16(d, 13);
  s.flags = u16(d, 15);
  s.compass = d[17];
  const std::size_t n = d[18];
  if (d.size() < kFixedDataBytes + 3 * n) return std::nullopt;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t at = kFixedDataBytes + 3 * i;
    s.sonar.push_back({d[at], u16(d, at + 1)});
  }
  s.tail.assign(d.begin() + static_cast<std::ptrdiff_t>(kFixedDataBytes + 3 * n), d.end());
  return s;
}

Packet standard_sip_packet(const StandardSip& s) {
  Packet p{s.moving ? kSipMoving : kSipStopped, {}};
  Bytes& d = p.data;
  put16(d, s.x_raw & 0x7FFFu);
  put16(d, s.y_raw & 0x7FFFu);
  put16(d, static_cast<std::uint16_t>(s.heading_raw));
  put16(d, static_cast<std::uint16_t>(s.left_vel_raw));
  put16(d, static_cast<std::uint16_t>(s.right_vel_raw));
  d.push_back(s.battery_dv);
  d.push_back(s.stall_lo);
  d.push_back(s.stall_hi);
  put16(d, static_cast<std::uint16_t>(s.control_raw));
  put16(d, s.flags);
  d.push_back(s.compass);
  d.push_back(static_cast<std::uint8_t>(s.sonar.size()));
  for (const SonarReading& r : s.sonar) {
    d.push_back(static_cast<std::uint8_t>(r.disc));
    put16(d, static_cast<unsigned>(r.range));
  }
  d.insert(d.end(), s.tail.begin(), s.tail.end());
  return p;
}

const RobotState& SipOdometry::update(const StandardSip& sip) {
  const double mm = params_.dist_conv_mm;
  if (!have_last_) {
    state_.pose.x_m = sip.x_raw * mm / 1000.0;
    state_.pose.y_m = sip.y_raw * mm / 1000.0;
    heading_rad_ = sip.heading_raw * params_.angle_conv_rad;
    have_last_ = true;
  } else {
    // Shorter way round on the 15-bit counters and the 4096-unit heading.
    const auto wrap = [](int d, int range) {
      d %= range;
      if (d > range / 2) d -= range;
      if (d < -range / 2) d += range;
      return d;
    };
    const int dx = wrap(static_cast<int>(sip.x_raw) - static_cast<int>(last_x_), 0x8000);
    const int dy = wrap(static_cast<int>(sip.y_raw) - static_cast<int>(last_y_), 0x8000);
    const int dth = wrap(static_cast<int>(sip.heading_raw) - static_cast<int>(last_heading_), 4096);
    state_.pose.x_m += dx * mm / 1000.0;
    state_.pose.y_m += dy * mm / 1000.0;
    state_.distance_m += std::hypot(dx, dy) * mm / 1000.0;
    heading_rad_ += dth * params_.angle_conv_rad;
  }
  last_x_ = sip.x_raw;
  last_y_ = sip.y_raw;
  last_heading_ = sip.heading_raw;
  state_.pose.yaw_rad = wrap_angle_rad(heading_rad_);
  state_.left_vel_m_s = sip.left_vel_raw * params_.vel_conv_mm_s / 1000.0;
  state_.right_vel_m_s = sip.right_vel_raw * params_.vel_conv_mm_s / 1000.0;
  state_.vel_m_s = 0.5 * (state_.left_vel_m_s + state_.right_vel_m_s);
  state_.rot_vel_rad_s = 0.5 * (sip.right_vel_raw - sip.left_vel_raw) * params_.vel_conv_mm_s *
                         params_.diff_conv_rad_per_mm;
  state_.battery_v = sip.battery_dv / 10.0;
  state_.moving = sip.moving;
  state_.motors_enabled = sip.motors_enabled();
  state_.left_stalled = sip.left_stalled();
  state_.right_stalled = sip.right_stalled();
  state_.front_bumpers = sip.front_bumpers();
  state_.rear_bumpers = sip.rear_bumpers();
  state_.flags = sip.flags;
  state_.sonar = sip.sonar;
  ++state_.sip_count;
  return state_;
}

void SipOdometry::reset() noexcept {
  state_ = RobotState{};
  have_last_ = false;
}

}  // namespace mvnav::pioneer
