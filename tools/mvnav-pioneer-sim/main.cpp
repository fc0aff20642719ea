// mvnav-pioneer-sim: a simulated Pioneer 2AT served on a pseudo-terminal, in real time.
// Prints the pty's slave path (one line) on stdout; point mvnav-pioneer --port at it.
// The robot itself is mvnav::pioneer::SimRobot; this is the pty plumbing around it.
#include "cli_common.hpp"
#include "render.hpp"

#include "mvnav/error.hpp"
#include "mvnav/io/output_target.hpp"
#include "mvnav/pioneer/sim_robot.hpp"
#include "mvnav/version.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <optional>
#include <numbers>
#include <poll.h>
#include <sys/stat.h>
#include <stdlib.h>
#include <string>
#include <termios.h>
#include <thread>
#include <unistd.h>

namespace {

using namespace std::chrono_literals;
using mvnav::ConfigError;
using mvnav::pioneer::SimRobot;
using mvnav::pioneer::SimRobotOptions;
using mvnav::pioneer::SimSession;

constexpr double kDeg = std::numbers::pi / 180.0;

volatile std::sig_atomic_t g_signal = 0;
extern "C" void on_signal(int sig) { g_signal = sig; }

/// The master side of a pty whose slave we also hold open (raw), so the slave's settings
/// are raw before any client opens it and the master never sees a hang-up between clients.
class Pty {
 public:
  Pty() {
    master_ = ::posix_openpt(O_RDWR | O_NOCTTY);
    if (master_ < 0 || ::grantpt(master_) != 0 || ::unlockpt(master_) != 0)
      throw mvnav::IoError(fmt::format("cannot create a pseudo-terminal: {}", std::strerror(errno)));
    const char* name = ::ptsname(master_);
    if (name == nullptr) throw mvnav::IoError(fmt::format("ptsname failed: {}", std::strerror(errno)));
    slave_name_ = name;
    slave_ = ::open(name, O_RDWR | O_NOCTTY);
    if (slave_ < 0) throw mvnav::IoError(fmt::format("cannot open '{}': {}", slave_name_, std::strerror(errno)));
    termios tio{};
    ::tcgetattr(slave_, &tio);
    ::cfmakeraw(&tio);
    ::tcsetattr(slave_, TCSANOW, &tio);
    ::fcntl(master_, F_SETFL, ::fcntl(master_, F_GETFL) | O_NONBLOCK);
  }
  ~Pty() {
    if (slave_ >= 0) ::close(slave_);
    if (master_ >= 0) ::close(master_);
  }
  Pty(const Pty&) = delete;
  Pty& operator=(const Pty&) = delete;
  [[nodiscard]] int master() const noexcept { return master_; }
  [[nodiscard]] const std::string& slave_name() const noexcept { return slave_name_; }

 private:
  int master_ = -1;
  int slave_ = -1;
  std::string slave_name_;
};

struct Options {
  std::string name = "MvnavSim";
  std::string subclass = "p2at";
  int bad_checksum_every = 0;
  bool split_packets = false;
  int garbage_bytes = 0;
  bool stale_open = false;
  bool silent = false;
  double start_x_mm = 0.0;
  double start_y_mm = 0.0;
  double start_heading_deg = 0.0;
  double encoder_scale = 1.0;
  double encoder_drift_deg_per_m = 0.0;
  std::string pose_out;
  bool exit_after_close = false;
  double max_seconds = 0.0;
  std::string link;
  mvnav::tools::RenderFlags render;  ///< --render-to and its camera/floor flags (render.hpp)
};

void write_pose(const std::string& path, const SimRobot& r) {
  const auto& s = r.stats();
  std::string text =
      "time_s,true_x_mm,true_y_mm,true_heading_deg,true_distance_mm,odom_x_mm,odom_y_mm,odom_heading_deg,"
      "sessions_opened,sessions_closed,watchdog_trips,stop_commands,bad_packets_received\n";
  text += fmt::format("{:.3f},{:.3f},{:.3f},{:.4f},{:.3f},{:.3f},{:.3f},{:.4f},{},{},{},{},{}\n", r.time_s(),
                      r.true_pose().x_m * 1000.0, r.true_pose().y_m * 1000.0,
                      r.true_heading_change_rad() / kDeg + r.options().start_pose.yaw_rad / kDeg,
                      r.true_distance_m() * 1000.0, r.odometry_pose().x_m * 1000.0, r.odometry_pose().y_m * 1000.0,
                      r.odometry_pose().yaw_rad / kDeg, s.sessions_opened, s.sessions_closed, s.watchdog_trips, s.stops,
                      s.bad_packets_received);
  try {
    mvnav::io::write_whole_file(path, text.data(), text.size());
  } catch (const mvnav::OutputError& e) {
    throw mvnav::OutputError(fmt::format("--pose-out: {}", e.what()));
  }
}

/// --link: a symlink to the pty. Only a symlink (a previous run's) is ever replaced, and
/// atomically; anything else at the path is left alone and refused.
void make_link(const std::string& link, const std::string& pty_path) {
  struct stat st {};
  if (::lstat(link.c_str(), &st) == 0 && !S_ISLNK(st.st_mode))
    throw mvnav::OutputError(fmt::format("--link '{}': something that is not a symlink is there; refusing to replace it",
                                         link));
  const std::string tmp = fmt::format("{}.tmp{}", link, ::getpid());
  std::error_code ec;
  std::filesystem::remove(tmp, ec);
  std::filesystem::create_symlink(pty_path, tmp, ec);
  if (!ec) std::filesystem::rename(tmp, link, ec);
  if (ec) {
    std::filesystem::remove(tmp);
    throw mvnav::OutputError(fmt::format("--link '{}': cannot create the symlink: {}", link, ec.message()));
  }
}

/// Removes --link at exit only while it is still our symlink to `pty_path`.
void remove_link(const std::string& link, const std::string& pty_path) noexcept {
  std::error_code ec;
  if (std::filesystem::is_symlink(link, ec) && std::filesystem::read_symlink(link, ec) == pty_path && !ec)
    std::filesystem::remove(link, ec);
}

int run(const Options& o) {
  SimRobotOptions so;
  so.identity = {o.name, "Pioneer", o.subclass};
  so.faults.bad_checksum_every = o.bad_checksum_every;
  so.faults.split_packets = o.split_packets;
  so.faults.leading_garbage_bytes = o.garbage_bytes;
  so.faults.stale_open = o.stale_open;
  so.faults.silent = o.silent;
  so.start_pose = {o.start_x_mm / 1000.0, o.start_y_mm / 1000.0, o.start_heading_deg * kDeg};
  so.encoder.scale = o.encoder_scale;
  so.encoder.drift_rad_per_m = o.encoder_drift_deg_per_m * kDeg;
  if (o.max_seconds < 0.0) throw ConfigError(fmt::format("--max-seconds {}: expected >= 0 (0 = no limit)", o.max_seconds));
  SimRobot robot(so);  // validates (ConfigError names the field)
  // The closed loop's camera: frames rendered from the robot's true pose (render.hpp).
  std::optional<mvnav::tools::RobotCamera> camera;
  if (!o.render.render_to.empty() || !o.render.truth.empty()) camera.emplace(o.render, so.start_pose);
  std::signal(SIGPIPE, SIG_IGN);  // a FIFO reader that goes away is an EPIPE, handled there

  Pty pty;
  if (!o.link.empty()) make_link(o.link, pty.slave_name());
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  fmt::print("{}\n", o.link.empty() ? pty.slave_name() : o.link);
  std::fflush(stdout);

  using Clock = std::chrono::steady_clock;
  const Clock::time_point t0 = Clock::now();
  double closed_at = -1.0;
  std::uint64_t dropped = 0;
  while (g_signal == 0) {
    pollfd p{pty.master(), POLLIN, 0};
    int wait_ms = 5;
    if (camera) {
      const double to_frame_ms = 1000.0 * (camera->next_frame_s() - std::chrono::duration<double>(Clock::now() - t0).count());
      wait_ms = std::clamp(static_cast<int>(std::floor(to_frame_ms)), 0, 5);
    }
    ::poll(&p, 1, wait_ms);
    std::uint8_t buf[512];
    while (true) {
      const ssize_t n = ::read(pty.master(), buf, sizeof buf);
      if (n <= 0) break;
      robot.receive(std::span<const std::uint8_t>(buf, static_cast<std::size_t>(n)));
    }
    const double now_s = std::chrono::duration<double>(Clock::now() - t0).count();
    if (now_s > robot.time_s()) robot.advance(now_s - robot.time_s());
    bool first = true;
    for (const auto& chunk : robot.take_output()) {
      if (!first && o.split_packets) std::this_thread::sleep_for(3ms);  // let the halves arrive apart
      first = false;
      if (::write(pty.master(), chunk.data(), chunk.size()) != static_cast<ssize_t>(chunk.size())) ++dropped;
    }
    if (camera) camera->service(robot);
    if (o.exit_after_close && robot.stats().sessions_opened > 0 && robot.session() != SimSession::kOpen) {
      if (closed_at < 0) closed_at = now_s;
      if (now_s - closed_at > 0.2) break;
    }
    if (o.max_seconds > 0 && now_s > o.max_seconds) {
      std::fprintf(stderr, "mvnav-pioneer-sim: --max-seconds %.1f reached\n", o.max_seconds);
      break;
    }
  }
  if (!o.pose_out.empty()) write_pose(o.pose_out, robot);
  if (camera) std::fprintf(stderr, "mvnav-pioneer-sim: %s\n", camera->finish(robot).c_str());
  if (!o.link.empty()) remove_link(o.link, pty.slave_name());
  const auto& s = robot.stats();
  std::fprintf(stderr, "%s",
               fmt::format("mvnav-pioneer-sim: {:.1f} s, {} sessions, {} packets in ({} bad), {} SIPs out, {} watchdog "
                           "trips, true pose x_mm={:.1f} y_mm={:.1f} heading_deg={:.2f}{}\n",
                           robot.time_s(), s.sessions_opened, s.packets_received, s.bad_packets_received, s.sips_sent,
                           s.watchdog_trips, robot.true_pose().x_m * 1000.0, robot.true_pose().y_m * 1000.0,
                           robot.true_pose().yaw_rad / kDeg,
                           dropped ? fmt::format(", {} writes dropped (nobody reading)", dropped) : std::string())
                   .c_str());
  return mvnav::tools::kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"mvnav-pioneer-sim: a simulated Pioneer 2AT on a pseudo-terminal (pioneer-protocol.md §10).\n"
               "Prints the pty path on stdout, then serves it in real time until SIGINT/SIGTERM (or --exit-after-close\n"
               "/ --max-seconds). SIPs every 100 ms while open, motors disabled until ENABLE, 300 mm/s^2 and\n"
               "100 deg/s^2 limits, 2 s watchdog. The true pose goes to --pose-out on exit.\n"
               "--render-to FIFO: also the robot's camera for a closed loop: renders the floor from the TRUE pose at\n"
               "--fps in real time (raw gray8 frames), with a per-frame --truth CSV and a summary line on exit.",
               "mvnav-pioneer-sim"};
  app.set_version_flag("--version", MVNAV_VERSION_STRING);
  Options o;
  app.add_option("--name", o.name, "robot name in the SYNC2 reply")->capture_default_str();
  app.add_option("--subclass", o.subclass, "subclass in the SYNC2 reply: p2at, p2at8, p2at8+")->capture_default_str();
  app.add_option("--bad-checksum-every", o.bad_checksum_every, "corrupt the checksum of every Nth SIP (0 = never)");
  app.add_flag("--split-packets", o.split_packets, "send every packet in two writes 3 ms apart");
  app.add_option("--garbage-bytes", o.garbage_bytes, "random bytes before every packet (0..200)");
  app.add_flag("--stale-open", o.stale_open, "start OPEN and streaming, as if an earlier client left it open");
  app.add_flag("--silent", o.silent, "never answer (a dead robot)");
  app.add_option("--start-x-mm", o.start_x_mm, "start x, mm (43200 puts the 15-bit X counter near rollover)");
  app.add_option("--start-y-mm", o.start_y_mm, "start y, mm");
  app.add_option("--start-heading-deg", o.start_heading_deg, "start heading, deg");
  app.add_option("--encoder-scale", o.encoder_scale, "reported/true distance, e.g. 1.07 for +7 % encoder error")
      ->capture_default_str();
  app.add_option("--encoder-drift-deg-per-m", o.encoder_drift_deg_per_m, "heading error per metre travelled, deg/m");
  app.add_option("--pose-out", o.pose_out, "write the final true and odometric pose (CSV) here on exit");
  app.add_flag("--exit-after-close", o.exit_after_close, "exit 0.2 s after the first client session closes");
  app.add_option("--max-seconds", o.max_seconds, "exit after this long, s (0 = no limit)");
  app.add_option("--link", o.link, "also make this symlink to the pty (and print it instead)");
  mvnav::tools::add_render_flags(app, o.render);
  return mvnav::tools::run_tool(app, argc, argv, [&] { return run(o); });
}
