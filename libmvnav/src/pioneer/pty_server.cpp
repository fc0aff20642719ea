#include "mvnav/pioneer/pty_server.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fcntl.h>
#include <numbers>
#include <poll.h>
#include <stdlib.h>
#include <termios.h>
#include <thread>
#include <unistd.h>

namespace mvnav::pioneer {

PtyServer::PtyServer() {
  master_ = ::posix_openpt(O_RDWR | O_NOCTTY);
  if (master_ < 0 || ::grantpt(master_) != 0 || ::unlockpt(master_) != 0)
    throw IoError(fmt::format("cannot create a pseudo-terminal: {}", std::strerror(errno)));
  const char* name = ::ptsname(master_);
  if (name == nullptr) throw IoError(fmt::format("ptsname failed: {}", std::strerror(errno)));
  slave_name_ = name;
  slave_ = ::open(name, O_RDWR | O_NOCTTY);
  if (slave_ < 0) throw IoError(fmt::format("cannot open '{}': {}", slave_name_, std::strerror(errno)));
  termios tio{};
  ::tcgetattr(slave_, &tio);
  ::cfmakeraw(&tio);
  ::tcsetattr(slave_, TCSANOW, &tio);
  ::fcntl(master_, F_SETFL, ::fcntl(master_, F_GETFL) | O_NONBLOCK);
}

PtyServer::~PtyServer() {
  if (slave_ >= 0) ::close(slave_);
  if (master_ >= 0) ::close(master_);
}

PtyServeResult PtyServer::serve(SimRobot& robot, const PtyServeOptions& o) {
  using Clock = std::chrono::steady_clock;
  const Clock::time_point t0 = Clock::now();
  const auto elapsed_s = [&] { return std::chrono::duration<double>(Clock::now() - t0).count(); };
  PtyServeResult result;
  double closed_at = -1.0;
  while (o.stop == nullptr || !o.stop->load()) {
    pollfd p{master_, POLLIN, 0};
    int wait_ms = 5;
    if (o.next_due_s) wait_ms = std::clamp(static_cast<int>(std::floor(1000.0 * (o.next_due_s() - elapsed_s()))), 0, 5);
    ::poll(&p, 1, wait_ms);
    std::uint8_t buf[512];
    while (true) {
      const ssize_t n = ::read(master_, buf, sizeof buf);
      if (n <= 0) break;
      robot.receive(std::span<const std::uint8_t>(buf, static_cast<std::size_t>(n)));
    }
    const double now_s = elapsed_s();
    if (now_s > robot.time_s()) robot.advance(now_s - robot.time_s());
    bool first = true;
    for (const auto& chunk : robot.take_output()) {
      // Let the halves arrive apart.
      if (!first && o.split_packets) std::this_thread::sleep_for(std::chrono::milliseconds(3));
      first = false;
      if (::write(master_, chunk.data(), chunk.size()) != static_cast<ssize_t>(chunk.size())) ++result.writes_dropped;
    }
    if (o.on_turn) o.on_turn(robot);
    if (o.exit_after_close && robot.stats().sessions_opened > 0 && robot.session() != SimSession::kOpen) {
      if (closed_at < 0) closed_at = now_s;
      if (now_s - closed_at > 0.2) {
        result.end = PtyServeEnd::kSessionClosed;
        return result;
      }
    }
    if (o.max_seconds > 0 && now_s > o.max_seconds) {
      result.end = PtyServeEnd::kMaxSeconds;
      return result;
    }
  }
  return result;
}

std::string pose_report_csv(const SimRobot& r) {
  constexpr double kDeg = std::numbers::pi / 180.0;
  const SimStats& s = r.stats();
  std::string text =
      "time_s,true_x_mm,true_y_mm,true_heading_deg,true_distance_mm,odom_x_mm,odom_y_mm,odom_heading_deg,"
      "sessions_opened,sessions_closed,watchdog_trips,stop_commands,bad_packets_received\n";
  text += fmt::format("{:.3f},{:.3f},{:.3f},{:.4f},{:.3f},{:.3f},{:.3f},{:.4f},{},{},{},{},{}\n", r.time_s(),
                      r.true_pose().x_m * 1000.0, r.true_pose().y_m * 1000.0,
                      r.true_heading_change_rad() / kDeg + r.options().start_pose.yaw_rad / kDeg,
                      r.true_distance_m() * 1000.0, r.odometry_pose().x_m * 1000.0, r.odometry_pose().y_m * 1000.0,
                      r.odometry_pose().yaw_rad / kDeg, s.sessions_opened, s.sessions_closed, s.watchdog_trips, s.stops,
                      s.bad_packets_received);
  return text;
}

}  // namespace mvnav::pioneer
