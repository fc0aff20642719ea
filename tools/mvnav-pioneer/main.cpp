// mvnav-pioneer: talk to a Pioneer 2 robot over its serial port (info, drive, stop,
// monitor). Parsing and wiring only; the protocol and session are mvnav::pioneer.
#include "cli_common.hpp"
#include "interrupt.hpp"

#include "mvnav/error.hpp"
#include "mvnav/pioneer/driver.hpp"
#include "mvnav/pioneer/routines.hpp"
#include "mvnav/pioneer/serial_port.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <numbers>
#include <string>

namespace {

using namespace std::chrono_literals;
using mvnav::ConfigError;
using mvnav::pioneer::PioneerDriver;
using mvnav::pioneer::PosixSerialPort;

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

void install_signal_handlers() {
  mvnav::tools::install_interrupt_handlers(/*hangup=*/true);
  std::signal(SIGPIPE, SIG_IGN);
}

/// Driver options whose handshake and motor wait end at Ctrl-C.
mvnav::pioneer::DriverOptions interruptible() {
  mvnav::pioneer::DriverOptions o;
  o.interrupt = mvnav::tools::interrupt_flag();
  return o;
}

struct Options {
  std::string port;
  int baud = 9600;
  double vel_mm_s = 0.0;
  double rvel_deg_s = 0.0;
  double seconds = 0.0;
  double monitor_seconds = 0.0;
  bool quiet = false;
};

void print_identity(const PioneerDriver& d, const std::string& port) {
  std::fprintf(stderr, "%s", fmt::format("connected to '{}' ({} {}) on {}\n", d.identity().name,
                                         d.identity().robot_class, d.identity().subclass, port)
                                 .c_str());
}

std::string pose_summary(const mvnav::pioneer::RobotState& s) {
  return fmt::format("x_mm={:.1f} y_mm={:.1f} heading_deg={:.2f} distance_mm={:.1f}", s.pose.x_m * 1000.0,
                     s.pose.y_m * 1000.0, s.pose.yaw_rad * kRadToDeg, s.distance_m * 1000.0);
}

int run_info(const Options& o) {
  PosixSerialPort port(o.port, o.baud);
  PioneerDriver d(port, interruptible());
  d.connect();
  d.poll(200ms);
  const auto& id = d.identity();
  const auto& p = d.params();
  const auto& s = d.state();
  const auto& raw = d.last_sip();
  fmt::print("name: {}\nclass: {}\nsubclass: {}\n", id.name, id.robot_class, id.subclass);
  fmt::print("factors: dist_conv_mm={} angle_conv_rad={:.7f} range_conv_mm={} diff_conv_rad_per_mm={}\n",
             p.dist_conv_mm, p.angle_conv_rad, p.range_conv_mm, p.diff_conv_rad_per_mm);
  fmt::print("sip: type=0x{:02X} x_raw={} y_raw={} heading_raw={} left_raw={} right_raw={} battery_v={:.1f} "
             "stall_left={} stall_right={} flags=0x{:04X} motors_enabled={} sonar_readings={}\n",
             raw.moving ? 0x33 : 0x32, raw.x_raw, raw.y_raw, raw.heading_raw, raw.left_vel_raw, raw.right_vel_raw,
             s.battery_v, s.left_stalled ? 1 : 0, s.right_stalled ? 1 : 0, s.flags, s.motors_enabled ? 1 : 0,
             s.sonar.size());
  fmt::print("pose: {}\n", pose_summary(s));
  d.close();
  return mvnav::tools::kExitOk;
}

int run_stop(const Options& o) {
  PosixSerialPort port(o.port, o.baud);
  PioneerDriver d(port, interruptible());
  d.connect();
  // In slices: Ctrl-C ends the wait (the STOP is already out).
  const bool still = mvnav::pioneer::stop_and_wait(d, 12, 250ms, mvnav::tools::interrupt_flag());
  fmt::print("{}\n", still ? "stopped" : "STOP sent; the robot still reported motion after 3 s");
  return still ? mvnav::tools::kExitOk : mvnav::tools::kExitInput;
}

int run_drive(const Options& o) {
  if (!(o.seconds > 0.0 && o.seconds <= 3600.0))
    throw ConfigError(fmt::format("--seconds {}: expected a duration in (0, 3600] s", o.seconds));
  if (std::abs(o.vel_mm_s) > 1200.0)
    throw ConfigError(fmt::format("--vel-mm-s {}: expected -1200..1200 (the Pioneer 2AT's MaxVelocity)", o.vel_mm_s));
  if (std::abs(o.rvel_deg_s) > 300.0)
    throw ConfigError(fmt::format("--rvel-deg-s {}: expected -300..300 (MaxRVelocity)", o.rvel_deg_s));
  PosixSerialPort port(o.port, o.baud);
  PioneerDriver d(port, interruptible());
  d.connect();
  if (!o.quiet) print_identity(d, o.port);
  mvnav::tools::ProgressLine progress(!o.quiet && mvnav::tools::stderr_is_terminal());
  const mvnav::pioneer::TimedDrive drive{o.vel_mm_s / 1000.0, o.rvel_deg_s / kRadToDeg, o.seconds};
  const mvnav::pioneer::DriveOutcome driven =
      mvnav::pioneer::drive_for(d, drive, o.port, mvnav::tools::interrupt_flag(), [&](double elapsed_s) {
        progress.update(std::lround(elapsed_s * 10.0), std::lround(o.seconds * 10.0));
      });
  progress.finish();
  const bool still = mvnav::pioneer::stop_and_close(d, 4s);
  fmt::print("{} {:.2f} s at vel_mm_s={} rvel_deg_s={}; wheel odometry: {}{}\n",
             driven.interrupted ? "interrupted after" : "drove", driven.driven_s, o.vel_mm_s, o.rvel_deg_s,
             pose_summary(d.state()), still ? "" : " (robot still moving at close)");
  if (driven.interrupted) {
    std::fprintf(stderr, "mvnav-pioneer: interrupted: STOP and CLOSE sent\n");
    return mvnav::tools::interrupted_exit_code();
  }
  return mvnav::tools::kExitOk;
}

int run_monitor(const Options& o) {
  if (o.monitor_seconds < 0.0)
    throw ConfigError(fmt::format("--seconds {}: expected a duration >= 0 s (0 = until Ctrl-C)", o.monitor_seconds));
  PosixSerialPort port(o.port, o.baud);
  PioneerDriver d(port, interruptible());
  d.connect();
  if (!o.quiet) print_identity(d, o.port);
  fmt::print("time_s,x_mm,y_mm,heading_deg,vel_mm_s,rotvel_deg_s,left_mm_s,right_mm_s,battery_v,left_stall,"
             "right_stall,front_bumpers,rear_bumpers,motors_enabled,moving,flags\n");
  mvnav::pioneer::stream_sips(d, o.monitor_seconds, mvnav::tools::interrupt_flag(), [](double t, const auto& s) {
    fmt::print("{:.3f},{:.1f},{:.1f},{:.2f},{:.1f},{:.2f},{:.1f},{:.1f},{:.1f},{},{},{},{},{},{},0x{:04X}\n", t,
               s.pose.x_m * 1000.0, s.pose.y_m * 1000.0, s.pose.yaw_rad * kRadToDeg, s.vel_m_s * 1000.0,
               s.rot_vel_rad_s * kRadToDeg, s.left_vel_m_s * 1000.0, s.right_vel_m_s * 1000.0, s.battery_v,
               s.left_stalled ? 1 : 0, s.right_stalled ? 1 : 0, s.front_bumpers, s.rear_bumpers,
               s.motors_enabled ? 1 : 0, s.moving ? 1 : 0, s.flags);
    std::fflush(stdout);
  });
  return mvnav::tools::kExitOk;
}

/// The subcommands, as added to the app.
struct Commands {
  CLI::App* info = nullptr;
  CLI::App* drive = nullptr;
  CLI::App* stop = nullptr;
};

Commands add_flags(CLI::App& app, Options& o) {
  app.add_option("--port", o.port, "serial device of the robot, e.g. /dev/ttyS0 or a pty")->required();
  app.add_option("--baud", o.baud, "baud rate: 9600 (P2OS default), 19200, 38400, 57600, 115200")
      ->capture_default_str();
  app.add_flag("-q,--quiet", o.quiet, "no connection message or progress on stderr");
  app.require_subcommand(1);
  CLI::App* info = app.add_subcommand("info", "print the robot's name/class/subclass and one decoded SIP, then close");
  CLI::App* drive = app.add_subcommand(
      "drive", "enable the motors, drive at the given velocities for --seconds keeping the link alive, stop, close");
  drive->add_option("--vel-mm-s", o.vel_mm_s, "forward velocity, mm/s (+ forward, -1200..1200)")->required();
  drive->add_option("--rvel-deg-s", o.rvel_deg_s, "rotational velocity, deg/s (+ counter-clockwise, -300..300)")
      ->capture_default_str();
  drive->add_option("--seconds", o.seconds, "how long to drive, s")->required();
  CLI::App* stop = app.add_subcommand("stop", "connect, send STOP, wait until the robot stands still, close");
  CLI::App* monitor = app.add_subcommand(
      "monitor", "stream decoded SIPs as CSV on stdout until Ctrl-C (or --seconds), then stop and close.\nColumns: "
                 "time_s,x_mm,y_mm,heading_deg,vel_mm_s,rotvel_deg_s,left_mm_s,right_mm_s,battery_v,left_stall,\n"
                 "right_stall,front_bumpers,rear_bumpers,motors_enabled,moving,flags (wheel odometry since connect)");
  monitor->add_option("--seconds", o.monitor_seconds, "stop after this long, s (0 = until Ctrl-C)")
      ->capture_default_str();
  return {info, drive, stop};
}

int run(const Commands& c, const Options& o) {
  install_signal_handlers();
  if (c.info->parsed()) return run_info(o);
  if (c.drive->parsed()) return run_drive(o);
  if (c.stop->parsed()) return run_stop(o);
  return run_monitor(o);
}

constexpr const char* kHelp = R"(mvnav-pioneer: connect to a Pioneer 2 robot (P2OS/AROS) over its serial port.
Exit codes: 0 ok, 2 bad command line, 3 serial port or robot error (timeout, lost link),
70 internal error, 130/143 interrupted by SIGINT/SIGTERM (a drive sends STOP first).
Ctrl-C or any error while driving sends STOP before exiting.)";

}  // namespace

int main(int argc, char** argv) {
  mvnav::tools::ToolApp tool({.name = "mvnav-pioneer", .description = kHelp, .quiet_ffmpeg = false});
  Options o;
  const Commands commands = add_flags(tool.app(), o);
  return tool.run(argc, argv, [&] { return run(commands, o); });
}
