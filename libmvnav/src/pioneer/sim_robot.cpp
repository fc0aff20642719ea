#include "mvnav/pioneer/sim_robot.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace mvnav::pioneer {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// Moves `v` towards `target` for `dt` seconds, at `accel` when speeding up and `decel`
// when slowing down (through zero first if the sign changes). Returns the new speed and
// adds the exact integral of the speed over the step to `integral`.
double ramp(double v, double target, double accel, double decel, double dt, double& integral) {
  double t = dt;
  while (t > 0.0 && v != target) {
    const bool slowing = (v > 0.0 && target < v) || (v < 0.0 && target > v);
    const double rate = slowing ? decel : accel;
    const bool through_zero = slowing && target != 0.0 && ((v > 0.0) != (target > 0.0));
    const double end = through_zero ? 0.0 : target;
    const double t_end = std::abs(end - v) / rate;
    if (t_end >= t) {
      const double v1 = v + (end > v ? rate : -rate) * t;
      integral += 0.5 * (v + v1) * t;
      return v1;
    }
    integral += 0.5 * (v + end) * t_end;
    v = end;
    t -= t_end;
  }
  integral += v * t;
  return v;
}

std::int16_t clamp16(double v) { return static_cast<std::int16_t>(std::clamp(std::lround(v), -32767L, 32767L)); }

}  // namespace

void SimRobotOptions::validate() const {
  const auto positive = [](double v, const char* field) {
    if (!(v > 0.0) || !std::isfinite(v))
      throw ConfigError(fmt::format("SimRobotOptions.{}: expected a positive number, got {}", field, v));
  };
  positive(sip_cycle_s, "sip_cycle_s");
  positive(watchdog_s, "watchdog_s");
  positive(trans_accel_m_s2, "trans_accel_m_s2");
  positive(trans_decel_m_s2, "trans_decel_m_s2");
  positive(rot_accel_rad_s2, "rot_accel_rad_s2");
  positive(rot_decel_rad_s2, "rot_decel_rad_s2");
  if (!(battery_v >= 0.0 && battery_v <= 25.5))
    throw ConfigError(fmt::format("SimRobotOptions.battery_v: expected 0..25.5 V, got {}", battery_v));
  positive(encoder.scale, "encoder.scale");
  if (!std::isfinite(encoder.drift_rad_per_m))
    throw ConfigError("SimRobotOptions.encoder.drift_rad_per_m: expected a finite number");
  if (faults.bad_checksum_every < 0)
    throw ConfigError(fmt::format("SimRobotOptions.faults.bad_checksum_every: expected >= 0, got {}",
                                  faults.bad_checksum_every));
  if (faults.leading_garbage_bytes < 0 || faults.leading_garbage_bytes > 200)
    throw ConfigError(fmt::format("SimRobotOptions.faults.leading_garbage_bytes: expected 0..200, got {}",
                                  faults.leading_garbage_bytes));
  if (!params_for_subclass(identity.subclass))
    throw ConfigError(fmt::format("SimRobotOptions.identity.subclass '{}': expected one of {}", identity.subclass,
                                  known_subclasses()));
  for (const std::string* s : {&identity.name, &identity.robot_class, &identity.subclass})
    if (s->find('\0') != std::string::npos || s->size() > 60)
      throw ConfigError("SimRobotOptions.identity: strings must be 0..60 characters without NUL");
}

SimRobot::SimRobot(SimRobotOptions options) : options_(std::move(options)) {
  options_.validate();
  params_ = *params_for_subclass(options_.identity.subclass);
  reset_working_params();
  true_pose_ = options_.start_pose;
  odom_pose_ = options_.start_pose;
  true_heading_rad_ = odom_heading_rad_ = options_.start_pose.yaw_rad;
  rng_ = options_.seed == 0 ? 1u : options_.seed;
  if (options_.faults.stale_open) {
    open_session();
    stats_.sessions_opened = 0;  // not ours
  }
}

void SimRobot::receive(std::span<const std::uint8_t> bytes) {
  parser_.feed(bytes);
  while (auto p = parser_.next()) {
    if (options_.faults.silent) continue;
    ++stats_.packets_received;
    handle(*p);
  }
  stats_.bad_packets_received = parser_.stats().bad_checksums + parser_.stats().bad_counts;
}

void SimRobot::handle(const Packet& p) {
  if (session_ == SimSession::kOpen)
    stats_.longest_silence_s = std::max(stats_.longest_silence_s, time_s_ - last_packet_s_);
  last_packet_s_ = time_s_;
  if (watchdog_tripped_) watchdog_tripped_ = false;  // resume towards the remembered setpoints
  if (session_ == SimSession::kOpen) {
    handle_open(p);
  } else {
    handle_sync(p);
  }
}

void SimRobot::handle_sync(const Packet& p) {
  const int expected = session_ == SimSession::kWaitSync0   ? 0
                       : session_ == SimSession::kWaitSync1 ? 1
                       : session_ == SimSession::kWaitSync2 ? 2
                                                            : -1;
  if (session_ == SimSession::kConnected) {
    if (p.type == static_cast<std::uint8_t>(Command::kOpen)) {
      open_session();
      return;
    }
    if (p.type == static_cast<std::uint8_t>(Command::kClose)) {
      session_ = SimSession::kWaitSync0;
      return;
    }
  }
  if (p.type == 0) {  // a SYNC0 always (re)starts the handshake
    emit(Packet{0, {}}, false);
    session_ = SimSession::kWaitSync1;
    return;
  }
  if (p.type == expected && expected == 1) {
    emit(Packet{1, {}}, false);
    session_ = SimSession::kWaitSync2;
    return;
  }
  if (p.type == expected && expected == 2) {
    emit(identity_packet(options_.identity), false);
    session_ = SimSession::kConnected;
    return;
  }
  if (session_ != SimSession::kConnected) session_ = SimSession::kWaitSync0;  // out of order: start over
}

void SimRobot::open_session() {
  session_ = SimSession::kOpen;
  motors_enabled_ = false;
  vel_set_m_s_ = rot_set_rad_s_ = 0.0;
  vel_m_s_ = rot_vel_rad_s_ = 0.0;
  watchdog_tripped_ = false;
  last_packet_s_ = time_s_;
  next_sip_s_ = time_s_ + options_.sip_cycle_s;
  ++stats_.sessions_opened;
}

void SimRobot::close_session() {
  session_ = SimSession::kWaitSync0;
  motors_enabled_ = false;
  sonar_on_ = false;
  vel_set_m_s_ = rot_set_rad_s_ = 0.0;
  vel_m_s_ = rot_vel_rad_s_ = 0.0;
  reset_working_params();  // spec §4.7
  ++stats_.sessions_closed;
}

void SimRobot::reset_working_params() noexcept {
  max_vel_m_s_ = params_.max_vel_m_s;
  max_rot_vel_rad_s_ = params_.max_rot_vel_rad_s;
  trans_accel_ = options_.trans_accel_m_s2;
  trans_decel_ = options_.trans_decel_m_s2;
  rot_accel_ = options_.rot_accel_rad_s2;
  rot_decel_ = options_.rot_decel_rad_s2;
}

void SimRobot::handle_open(const Packet& p) {
  const std::optional<int> arg = int_argument(p);
  const double a = arg.value_or(0);
  switch (static_cast<Command>(p.type)) {
    case Command::kPulse: break;
    case Command::kOpen: break;  // already open
    case Command::kClose: close_session(); break;
    case Command::kEnable:
      motors_enabled_ = arg.value_or(0) != 0;
      if (!motors_enabled_) vel_m_s_ = rot_vel_rad_s_ = 0.0;
      break;
    case Command::kSetA:
      if (a > 0) trans_accel_ = a / 1000.0;
      if (a < 0) trans_decel_ = -a / 1000.0;
      break;
    case Command::kSetV:
      if (a > 0) max_vel_m_s_ = std::min(a / 1000.0, params_.max_vel_m_s);
      break;
    case Command::kSetO:
      odom_pose_ = Pose2{};
      odom_heading_rad_ = 0.0;
      break;
    case Command::kSetRv:
      if (a > 0) max_rot_vel_rad_s_ = std::min(a * kDeg, params_.max_rot_vel_rad_s);
      break;
    case Command::kVel: vel_set_m_s_ = a / 1000.0; break;
    case Command::kRotate:
    case Command::kRVel: rot_set_rad_s_ = a * kDeg; break;
    case Command::kSetRa:
      if (a > 0) rot_accel_ = a * kDeg;
      if (a < 0) rot_decel_ = -a * kDeg;
      break;
    case Command::kSonar: sonar_on_ = (arg.value_or(0) & 1) != 0; break;
    case Command::kStop:
      ++stats_.stops;
      vel_set_m_s_ = rot_set_rad_s_ = 0.0;
      break;
    case Command::kEStop:
      ++stats_.stops;
      vel_set_m_s_ = rot_set_rad_s_ = 0.0;
      vel_m_s_ = rot_vel_rad_s_ = 0.0;
      break;
    case Command::kVel2: {
      const Vel2Units u = split_vel2_argument(arg.value_or(0));
      const double left = u.left * params_.vel2_divisor_mm_s;
      const double right = u.right * params_.vel2_divisor_mm_s;
      vel_set_m_s_ = 0.5 * (left + right) / 1000.0;
      rot_set_rad_s_ = 0.5 * (right - left) * params_.diff_conv_rad_per_mm;
      break;
    }
    default: break;  // accepted, no effect in the simulation
  }
}

void SimRobot::emit(const Packet& p, bool is_sip) {
  Bytes bytes = encode(p);
  ++stats_.packets_sent;
  if (is_sip) {
    ++stats_.sips_sent;
    const int every = options_.faults.bad_checksum_every;
    if (every > 0 && stats_.sips_sent % static_cast<std::uint64_t>(every) == 0) bytes.back() ^= 0x5A;
  }
  Bytes first;
  for (int i = 0; i < options_.faults.leading_garbage_bytes; ++i) {
    rng_ = rng_ * 1664525u + 1013904223u;  // LCG, deterministic per seed
    first.push_back(static_cast<std::uint8_t>(rng_ >> 24));
  }
  if (options_.faults.split_packets) {
    const std::size_t cut = 1 + stats_.packets_sent % (bytes.size() - 1);
    first.insert(first.end(), bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(cut));
    output_.push_back(std::move(first));
    output_.emplace_back(bytes.begin() + static_cast<std::ptrdiff_t>(cut), bytes.end());
  } else {
    first.insert(first.end(), bytes.begin(), bytes.end());
    output_.push_back(std::move(first));
  }
}

void SimRobot::send_sip() {
  const double mm = params_.dist_conv_mm;
  StandardSip s;
  s.moving = vel_m_s_ != 0.0 || rot_vel_rad_s_ != 0.0;
  s.x_raw = static_cast<std::uint16_t>(std::llround(odom_pose_.x_m * 1000.0 / mm) & 0x7FFF);
  s.y_raw = static_cast<std::uint16_t>(std::llround(odom_pose_.y_m * 1000.0 / mm) & 0x7FFF);
  long th = std::lround(wrap_angle_rad(odom_heading_rad_) / params_.angle_conv_rad);
  if (th >= 2048) th -= 4096;
  s.heading_raw = static_cast<std::int16_t>(th);
  // What the encoders measure: scaled speeds, drifting turn rate.
  const double v_enc_mm = vel_m_s_ * options_.encoder.scale * 1000.0;
  const double w_enc = rot_vel_rad_s_ * options_.encoder.scale + options_.encoder.drift_rad_per_m * std::abs(vel_m_s_);
  const double half_diff_mm = w_enc / params_.diff_conv_rad_per_mm;
  s.left_vel_raw = clamp16((v_enc_mm - half_diff_mm) / params_.vel_conv_mm_s);
  s.right_vel_raw = clamp16((v_enc_mm + half_diff_mm) / params_.vel_conv_mm_s);
  s.battery_dv = static_cast<std::uint8_t>(std::lround(options_.battery_v * 10.0));
  s.control_raw = s.heading_raw;
  s.flags = static_cast<std::uint16_t>((motors_enabled_ ? 1u : 0u) | (sonar_on_ ? 2u : 0u));
  s.tail = Bytes(5, 0);
  emit(standard_sip_packet(s), true);
}

void SimRobot::step(double dt) {
  const bool drive = session_ == SimSession::kOpen && motors_enabled_ && !watchdog_tripped_;
  const double v_target = drive ? std::clamp(vel_set_m_s_, -max_vel_m_s_, max_vel_m_s_) : 0.0;
  const double w_target = drive ? std::clamp(rot_set_rad_s_, -max_rot_vel_rad_s_, max_rot_vel_rad_s_) : 0.0;
  double ds = 0.0;
  double dth = 0.0;
  vel_m_s_ = ramp(vel_m_s_, v_target, trans_accel_, trans_decel_, dt, ds);
  rot_vel_rad_s_ = ramp(rot_vel_rad_s_, w_target, rot_accel_, rot_decel_, dt, dth);
  // Exact distance and turn over the step; midpoint heading for the position.
  const double mid = true_heading_rad_ + 0.5 * dth;
  true_pose_.x_m += ds * std::cos(mid);
  true_pose_.y_m += ds * std::sin(mid);
  true_heading_rad_ += dth;
  true_pose_.yaw_rad = wrap_angle_rad(true_heading_rad_);
  true_distance_m_ += std::abs(ds);
  true_heading_change_rad_ += dth;
  // The encoders' view of the same step.
  const double ds_enc = ds * options_.encoder.scale;
  const double dth_enc = dth * options_.encoder.scale + options_.encoder.drift_rad_per_m * std::abs(ds);
  const double mid_enc = odom_heading_rad_ + 0.5 * dth_enc;
  odom_pose_.x_m += ds_enc * std::cos(mid_enc);
  odom_pose_.y_m += ds_enc * std::sin(mid_enc);
  odom_heading_rad_ += dth_enc;
  odom_pose_.yaw_rad = wrap_angle_rad(odom_heading_rad_);
}

void SimRobot::advance(double dt_s) {
  if (!(dt_s >= 0.0) || !std::isfinite(dt_s))
    throw ConfigError(fmt::format("SimRobot::advance: expected a time step >= 0 s, got {}", dt_s));
  constexpr double kMaxStep = 0.001;
  double left = dt_s;
  while (left > 0.0) {
    double dt = std::min(left, kMaxStep);
    // Land exactly on SIP times so each SIP reports the state at its own time.
    if (session_ == SimSession::kOpen && next_sip_s_ > time_s_) dt = std::min(dt, next_sip_s_ - time_s_);
    step(dt);
    time_s_ += dt;
    left -= dt;
    if (session_ == SimSession::kOpen) {
      if (!watchdog_tripped_ && time_s_ - last_packet_s_ > options_.watchdog_s) {
        watchdog_tripped_ = true;
        ++stats_.watchdog_trips;
      }
      if (time_s_ >= next_sip_s_ - 1e-12) {
        if (!options_.faults.silent) send_sip();
        next_sip_s_ += options_.sip_cycle_s;
      }
    }
    if (left < 1e-12) break;
  }
}

std::vector<Bytes> SimRobot::take_output() {
  std::vector<Bytes> out(std::make_move_iterator(output_.begin()), std::make_move_iterator(output_.end()));
  output_.clear();
  return out;
}

SimRobotPort::SimRobotPort(SimRobot& robot, std::chrono::microseconds step) : robot_(robot), step_(step) {
  if (step_.count() <= 0) throw ConfigError("SimRobotPort: the time step must be positive");
}

void SimRobotPort::write(std::span<const std::uint8_t> bytes) {
  written_.insert(written_.end(), bytes.begin(), bytes.end());
  if (!connected_) throw SerialError(fmt::format("serial port '{}': device disappeared", name()));
  robot_.receive(bytes);
}

void SimRobotPort::pull() {
  for (Bytes& chunk : robot_.take_output()) pending_.push_back(std::move(chunk));
}

std::size_t SimRobotPort::read(std::span<std::uint8_t> buffer, std::chrono::milliseconds timeout) {
  if (!connected_) throw SerialError(fmt::format("serial port '{}': device disappeared", name()));
  const double step_s = std::chrono::duration<double>(step_).count();
  const double end_s = robot_.time_s() + std::chrono::duration<double>(timeout).count();
  pull();
  while (pending_.empty() && robot_.time_s() < end_s - 1e-9) {
    robot_.advance(std::min(step_s, end_s - robot_.time_s()));
    pull();
  }
  if (pending_.empty()) return 0;
  Bytes& chunk = pending_.front();
  const std::size_t n = std::min(buffer.size(), chunk.size());
  std::copy_n(chunk.begin(), n, buffer.begin());
  if (n == chunk.size()) {
    pending_.pop_front();
  } else {
    chunk.erase(chunk.begin(), chunk.begin() + static_cast<std::ptrdiff_t>(n));
  }
  return n;
}

void SimRobotPort::flush_input() {
  pull();
  pending_.clear();
}

std::string SimRobotPort::name() const { return "sim:" + robot_.options().identity.name; }

std::chrono::steady_clock::time_point SimRobotPort::now() const {
  return std::chrono::steady_clock::time_point{} +
         std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(robot_.time_s()));
}

std::function<std::chrono::steady_clock::time_point()> SimRobotPort::clock() const {
  return [this] { return now(); };
}

void SimRobotPort::idle(std::chrono::milliseconds span) {
  robot_.advance(std::chrono::duration<double>(span).count());
  pull();
}

}  // namespace mvnav::pioneer
