// mvnav-pioneer-sim: a simulated Pioneer 2AT served on a pseudo-terminal, in real time.
// Prints the pty's slave path (one line) on stdout; point mvnav-pioneer --port at it.
// The robot is mvnav::pioneer::SimRobot, served by mvnav::pioneer::PtyServer; flags, wiring
// and the summaries here.
#include "cli_common.hpp"
#include "render.hpp"

#include "mvnav/error.hpp"
#include "mvnav/io/output_target.hpp"
#include "mvnav/io/symlink.hpp"
#include "mvnav/pioneer/pty_server.hpp"
#include "mvnav/pioneer/sim_robot.hpp"

#include <fmt/format.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <memory>
#include <numbers>
#include <string>

namespace {

using mvnav::ConfigError;
using mvnav::pioneer::SimRobot;
using mvnav::pioneer::SimRobotOptions;

constexpr double kDeg = std::numbers::pi / 180.0;

// Raised by SIGINT/SIGTERM: the server ends its loop, then the outputs are written.
std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop.store(true); }

struct Options {
  /// --name, --subclass, the fault flags and --encoder-scale, bound to the robot's own options.
  SimRobotOptions robot;
  double start_x_mm = 0.0;
  double start_y_mm = 0.0;
  double start_heading_deg = 0.0;
  double encoder_drift_deg_per_m = 0.0;
  std::string pose_out;
  bool exit_after_close = false;
  double max_seconds = 0.0;
  std::string link;
  mvnav::tools::RenderFlags render;  ///< --render-to and its camera/floor flags (render.hpp)
};

void write_pose(const std::string& path, const SimRobot& robot) {
  const std::string text = mvnav::pioneer::pose_report_csv(robot);
  try {
    mvnav::io::write_whole_file(path, text.data(), text.size());
  } catch (const mvnav::OutputError& e) {
    throw mvnav::OutputError(fmt::format("--pose-out: {}", e.what()));
  }
}

int run(const Options& o) {
  SimRobotOptions so = o.robot;
  so.start_pose = {o.start_x_mm / 1000.0, o.start_y_mm / 1000.0, o.start_heading_deg * kDeg};
  so.encoder.drift_rad_per_m = o.encoder_drift_deg_per_m * kDeg;
  if (o.max_seconds < 0.0) throw ConfigError(fmt::format("--max-seconds {}: expected >= 0 (0 = no limit)", o.max_seconds));
  SimRobot robot(so);  // validates (ConfigError names the field)
  // The closed loop's camera: frames rendered from the robot's true pose (render.hpp).
  std::unique_ptr<mvnav::sim::CameraStream> camera;
  if (!o.render.render_to.empty() || !o.render.truth.empty()) camera = mvnav::tools::make_camera(o.render, so.start_pose);
  std::signal(SIGPIPE, SIG_IGN);  // a FIFO reader that goes away is an EPIPE, handled there

  mvnav::pioneer::PtyServer pty;
  if (!o.link.empty()) {
    try {
      mvnav::io::replace_symlink(o.link, pty.slave_name());
    } catch (const mvnav::OutputError& e) {
      throw mvnav::OutputError(fmt::format("--link {}", e.what()));
    }
  }
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  fmt::print("{}\n", o.link.empty() ? pty.slave_name() : o.link);
  std::fflush(stdout);

  mvnav::pioneer::PtyServeOptions serve;
  serve.split_packets = so.faults.split_packets;
  serve.exit_after_close = o.exit_after_close;
  serve.max_seconds = o.max_seconds;
  serve.stop = &g_stop;
  // What the camera samples of the robot: its true pose and speed, and the set point.
  const auto sample = [](const SimRobot& r) {
    return mvnav::sim::RobotSample{r.time_s(), r.true_pose(), r.vel_setpoint_m_s(), r.true_vel_m_s()};
  };
  if (camera) {
    serve.next_due_s = [&] { return camera->next_frame_s(); };
    serve.on_turn = [&](const SimRobot& r) { camera->service(sample(r)); };
  }
  const mvnav::pioneer::PtyServeResult served = pty.serve(robot, serve);
  if (served.end == mvnav::pioneer::PtyServeEnd::kMaxSeconds)
    fmt::print(stderr, "mvnav-pioneer-sim: --max-seconds {:.1f} reached\n", o.max_seconds);
  if (!o.pose_out.empty()) write_pose(o.pose_out, robot);
  if (camera) fmt::print(stderr, "mvnav-pioneer-sim: {}\n", mvnav::tools::finish_camera(*camera, o.render, sample(robot)));
  if (!o.link.empty()) mvnav::io::remove_symlink_to(o.link, pty.slave_name());
  const auto& s = robot.stats();
  fmt::print(stderr,
             "mvnav-pioneer-sim: {:.1f} s, {} sessions, {} packets in ({} bad), {} SIPs out, {} watchdog trips, "
             "true pose x_mm={:.1f} y_mm={:.1f} heading_deg={:.2f}{}\n",
             robot.time_s(), s.sessions_opened, s.packets_received, s.bad_packets_received, s.sips_sent,
             s.watchdog_trips, robot.true_pose().x_m * 1000.0, robot.true_pose().y_m * 1000.0,
             robot.true_pose().yaw_rad / kDeg,
             served.writes_dropped ? fmt::format(", {} writes dropped (nobody reading)", served.writes_dropped)
                                   : std::string());
  return mvnav::tools::kExitOk;
}

void add_flags(CLI::App& app, Options& o) {
  app.add_option("--name", o.robot.identity.name, "robot name in the SYNC2 reply")->capture_default_str();
  app.add_option("--subclass", o.robot.identity.subclass, "subclass in the SYNC2 reply: p2at, p2at8, p2at8+")
      ->capture_default_str();
  app.add_option("--bad-checksum-every", o.robot.faults.bad_checksum_every,
                 "corrupt the checksum of every Nth SIP (0 = never)");
  app.add_flag("--split-packets", o.robot.faults.split_packets, "send every packet in two writes 3 ms apart");
  app.add_option("--garbage-bytes", o.robot.faults.leading_garbage_bytes,
                 "random bytes before every packet (0..200)");
  app.add_flag("--stale-open", o.robot.faults.stale_open,
               "start OPEN and streaming, as if an earlier client left it open");
  app.add_flag("--silent", o.robot.faults.silent, "never answer (a dead robot)");
  app.add_option("--start-x-mm", o.start_x_mm, "start x, mm (43200 puts the 15-bit X counter near rollover)");
  app.add_option("--start-y-mm", o.start_y_mm, "start y, mm");
  app.add_option("--start-heading-deg", o.start_heading_deg, "start heading, deg");
  app.add_option("--encoder-scale", o.robot.encoder.scale, "reported/true distance, e.g. 1.07 for +7 % encoder error")
      ->capture_default_str();
  app.add_option("--encoder-drift-deg-per-m", o.encoder_drift_deg_per_m, "heading error per metre travelled, deg/m");
  app.add_option("--pose-out", o.pose_out, "write the final true and odometric pose (CSV) here on exit");
  app.add_flag("--exit-after-close", o.exit_after_close, "exit 0.2 s after the first client session closes");
  app.add_option("--max-seconds", o.max_seconds, "exit after this long, s (0 = no limit)");
  app.add_option("--link", o.link, "also make this symlink to the pty (and print it instead)");
  mvnav::tools::add_render_flags(app, o.render);
}

constexpr const char* kHelp = R"(mvnav-pioneer-sim: a simulated Pioneer 2AT on a pseudo-terminal (pioneer-protocol.md §10).
Prints the pty path on stdout, then serves it in real time until SIGINT/SIGTERM (or --exit-after-close
/ --max-seconds). SIPs every 100 ms while open, motors disabled until ENABLE, 300 mm/s^2 and
100 deg/s^2 limits, 2 s watchdog. The true pose goes to --pose-out on exit.
--render-to FIFO: also the robot's camera for a closed loop: renders the floor from the TRUE pose at
--fps in real time (raw gray8 frames), with a per-frame --truth CSV and a summary line on exit.)";

}  // namespace

int main(int argc, char** argv) {
  mvnav::tools::ToolApp tool({.name = "mvnav-pioneer-sim", .description = kHelp, .quiet_ffmpeg = false});
  Options o;
  add_flags(tool.app(), o);
  return tool.run(argc, argv, [&] { return run(o); });
}
