// mvnav-cliff: live precipice detection. Camera / URL / file -> the library's run of a watch
// (mvnav::av::CliffSession: LiveCliffWatch over a CliffWatch, its rows, the robot's stop),
// one CSV row per decision. Flags, files and messages here: status, the endings (input end,
// PANIC, loss, interrupt) and their summaries.
#include "camera_options.hpp"
#include "cli_common.hpp"
#include "cliff_pictures.hpp"
#include "field_input.hpp"
#include "interrupt.hpp"
#include "live_options.hpp"
#include "odometry_options.hpp"
#include "precipice_options.hpp"
#include "robot_flags.hpp"
#include "setup_file.hpp"

#include "mvnav/av/cliff_session.hpp"
#include "mvnav/av/live_source.hpp"
#include "mvnav/cliff_watch.hpp"
#include "mvnav/error.hpp"
#include "mvnav/pioneer/robot_link.hpp"

#include <fmt/format.h>

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace {

constexpr int kExitPanic = 10;  ///< --stop-on-panic: stopped at the first PANIC

struct Options {
  std::string input;
  std::string output = "-";
  bool stop_on_panic = false;
  mvnav::tools::CameraFlags camera;
  mvnav::tools::OdometryFlags odometry;  // planar by default; --method thesis for the thesis' detector
  mvnav::tools::PrecipiceFlags precipice;
  mvnav::tools::LiveFlags live;
  mvnav::tools::RobotFlags robot;
  mvnav::tools::CliffPictureFlags pictures;  // --overlay, --snapshot: cliff_pictures.hpp
};

/// One run of mvnav-cliff, from the opened input to its exit code.
class CliffRun {
 public:
  explicit CliffRun(const Options& opt) : opt_(opt), wording_{"--snapshot", "--realtime", opt.input} {
    mvnav::CliffWatchParams params;
    params.method = mvnav::parse_odometry_method(opt.odometry.method, "--method");
    params.thesis = opt.odometry.to_params();
    params.precipice = opt.precipice.to_params(opt.odometry.method);
    params.thesis_debug = opt.pictures.any();
    opt.camera.validate();  // flag errors before anything is opened
    if (!opt.robot.enabled() && (opt.robot.drive_cm_s > 0.0 || !opt.robot.wheel_log.empty()))
      throw mvnav::ConfigError("--drive-cm-s and --wheel-log need --pioneer DEV");
    mvnav::av::LiveOptions lo = opt.live.to_options();
    lo.copy_luma = opt.pictures.any();
    lo.lossless_files = true;  // a file is analysed frame by frame; --realtime paces it like a camera
    mvnav::tools::check_snapshot_flags(opt.pictures);
    out_ = std::make_unique<mvnav::tools::OutputFile>(opt.output);
    mvnav::tools::install_interrupt_handlers();
    lo.interrupt = mvnav::tools::interrupt_flag();
    auto live = std::make_unique<mvnav::av::LiveSource>(opt.input, lo);
    mvnav::tools::print_live_setup("mvnav-cliff", *live);
    // Vectors of a real lens or mount are analysed in the ideal camera (rectify.hpp).
    const mvnav::CameraSetup setup = opt.camera.to_setup(live->width_px(), live->height_px());
    session_ = std::make_unique<mvnav::av::CliffSession>(std::move(live), setup, params);
    if (opt.pictures.any()) pictures_.emplace(mvnav::tools::picture_params(opt.pictures), mvnav::tools::picture_files(
        opt.pictures, opt.input, session_->source().frame_rate_hz()), session_->watch());
    wheel_log_ = std::make_unique<mvnav::tools::OutputFile>(opt.robot.wheel_log);
    if (wheel_log_->active()) wheel_log_->stream() << mvnav::pioneer::wheel_log_header() << '\n';
    if (opt.robot.enabled()) connect_robot();
    fmt::print(stderr, "mvnav-cliff: {} odometry, {} precipice detector{}\n", opt.odometry.method,
               mvnav::to_string(params.precipice.method),
               session_->source().lossless()
                   ? "; the file is read frame by frame (no drops; --realtime paces it like a camera)"
                   : "");
    tty_ = mvnav::tools::stderr_is_terminal();
  }

  int run() {
    mvnav::av::CliffRunOptions o;
    o.robot = robot_ ? &*robot_ : nullptr;
    o.commanded_forward = opt_.precipice.commanded_forward;
    o.interrupt = mvnav::tools::interrupt_flag();
    o.stop_on_panic = opt_.stop_on_panic;
    o.csv = &out_->stream();
    o.robot_log = wheel_log_->active() ? &wheel_log_->stream() : nullptr;
    o.pictures = pictures_ ? &*pictures_ : nullptr;
    o.on_decision = [this](const mvnav::av::CliffDecision& d) { show(d); };
    return finish(session_->run(o));
  }

 private:
  void connect_robot() {
    const mvnav::tools::RobotFlags& rf = opt_.robot;
    mvnav::pioneer::DriverOptions driver;
    driver.interrupt = mvnav::tools::interrupt_flag();
    robot_.emplace(rf.port, rf.baud, rf.to_params(), driver);
    fmt::print(stderr, "mvnav-cliff: robot {}{}\n", robot_->describe(),
               rf.drive_cm_s > 0.0 ? fmt::format(", driving forward at {} cm/s once frames arrive", rf.drive_cm_s)
                                   : std::string(", not driven (stopped on PANIC)"));
  }

  /// A decision's messages: E_STOP, the status line.
  void show(const mvnav::av::CliffDecision& d) {
    const mvnav::PrecipiceReport& r = *d.event.report;
    if (d.event.emergency_stop)
      fmt::print(stderr, "mvnav-cliff: E_STOP sent (STOP could not brake in time from {:.0f} cm/s)\n",
                 robot_->state().vel_m_s * 100.0);
    if (tty_)
      fmt::print(stderr, "\rframe {:6d} {:8} {:8} {:>15} {:6.1f} ms {:4d} dropped ", d.frame, d.motion,
                 mvnav::to_string(r.state), r.panic ? mvnav::to_string(r.reason) : std::string_view{},
                 d.event.latency_ms, session_->frame().dropped_total);
  }

  /// The run's end: the logs completed (marked when the input was lost), the summaries and
  /// pictures, the closing message; the exit code, or the lost input's error.
  int finish(const mvnav::av::CliffRunOutcome& end) {
    using End = mvnav::av::CliffRunOutcome::End;
    if (end.end == End::kLost) {
      // Both logs keep what they had, marked, like any output of a run that ended early.
      out_->commit_incomplete("the input was lost mid-run");
      wheel_log_->commit_incomplete("the input was lost mid-run");
    } else {
      out_->commit();
      if (wheel_log_->active()) wheel_log_->commit();
    }
    const mvnav::CliffWatchCounts& n = session_->watch().counts();
    const mvnav::av::LiveCliffStats st = session_->stats();
    fmt::print(stderr, "{}mvnav-cliff: {} frames, {} PANIC{}, latency capture->decision median {:.1f} ms, p95 {:.1f} "
               "ms, max {:.1f} ms, {} dropped\n", tty_ && n.frames > 0 ? "\n" : "", n.frames, n.panics,
               n.first_panic_frame >= 0 ? fmt::format(" (first at frame {})", n.first_panic_frame) : "",
               st.latency_median_ms, st.latency_p95_ms, st.latency_max_ms, st.frames_dropped);
    if (end.end == End::kEnded) {
      if (n.frames == 0) throw mvnav::FormatError(fmt::format("'{}' delivered no frames", opt_.input));
      if (pictures_) pictures_->finish_or_throw(wording_);  // a picture not written, a snapshot frame missing
      if (pictures_) fmt::print(stderr, "mvnav-cliff: {}\n", pictures_->summary());
      return mvnav::tools::kExitOk;
    }
    for (const std::string& line : pictures_ ? pictures_->finish_warnings(wording_) : std::vector<std::string>{})
      fmt::print(stderr, "mvnav-cliff: warning: {}\n", line);
    if (end.end == End::kInterrupted) {
      fmt::print(stderr, "mvnav-cliff: interrupted ({}){} (exit {})\n", mvnav::tools::interrupt_signal_name(),
                 robot_ ? ": robot stopped" : "", mvnav::tools::interrupted_exit_code());
      return mvnav::tools::interrupted_exit_code();
    }
    if (pictures_) fmt::print(stderr, "mvnav-cliff: {}\n", pictures_->summary());
    if (end.end == End::kLost) {
      fmt::print(stderr, "mvnav-cliff: PANIC: the input was lost mid-run\n");
      std::rethrow_exception(end.error);
    }
    fmt::print(stderr, "mvnav-cliff: PANIC at frame {} ({:.3f} s, {}): stopping (exit {})\n", end.report.frame_index,
               end.report.time_s, mvnav::to_string(end.report.reason), kExitPanic);
    return kExitPanic;
  }

  const Options& opt_;
  const mvnav::viz::SnapshotWording wording_;
  std::unique_ptr<mvnav::tools::OutputFile> out_;
  std::unique_ptr<mvnav::av::CliffSession> session_;
  std::optional<mvnav::viz::WatchPictures> pictures_;
  std::unique_ptr<mvnav::tools::OutputFile> wheel_log_;
  std::optional<mvnav::pioneer::RobotLink> robot_;
  bool tty_ = false;
};

void add_flags(CLI::App& app, Options& opt) {
  app.add_option("INPUT", opt.input, "camera device (/dev/video0), FFmpeg URL, or video file")->required();
  app.add_option("-o,--output", opt.output, "per-frame CSV file ('-' = stdout)")->capture_default_str();
  app.add_flag("--stop-on-panic", opt.stop_on_panic, "exit with code 10 at the first PANIC (after writing its row)");
  mvnav::tools::add_camera_flags(app, opt.camera);
  mvnav::tools::add_odometry_flags(app, opt.odometry);
  mvnav::tools::add_precipice_flags(app, opt.precipice);
  mvnav::tools::add_live_flags(app, opt.live);
  mvnav::tools::add_robot_flags(app, opt.robot);
  mvnav::tools::add_cliff_picture_flags(app, opt.pictures);
}

constexpr const char* kHelp = R"(mvnav-cliff: live precipice (floor edge) detection from encoder motion vectors.
INPUT is a V4L2 camera (/dev/videoN), any FFmpeg URL, or a video file. A file is analysed frame by
frame, as fast as the machine allows, the same rows on every run (--realtime paces it like a camera,
dropping the oldest frame when behind, as for a camera). Raw camera frames are re-encoded for their
vectors; H.264 is decoded directly. Odometry: --method planar (default; the detector judges every
patch against the floor motion the (v, w) estimate predicts, on any path with a forward component)
or --method thesis (the thesis' classifier and detector: FORWARD frames only).
Per-frame CSV on stdout or -o: frame,time_s,motion,watching,warning,panic,state,reason,latency_ms
(state CLEAR/WATCHING/WARNING/PANIC; reason none, edge, too few vectors, stale frame, frame gap, no
data, motion mismatch, view lost, input lost; latency = frame capture -> decision, ms). While moving,
no frame for more than --max-frame-gap-frames frame periods is PANIC at once: a row with motion STALL
(frame = the last one's, time_s = now on the frames' clock) per frame period while the stall lasts.
FIFOs, pipes and raw devices are stamped on arrival. A one-line live status on stderr when it is a
terminal. Same setup file and camera/odometry flags as mvnav-odom.
Exit codes: 0 the input ended (no --stop-on-panic, or no PANIC), 10 --stop-on-panic stopped at the
first PANIC, 2 usage, 3 input: missing/busy camera, unsupported format, nothing from a FIFO within
--open-timeout-s, or the input lost mid-run (its last CSV row is motion LOST, state PANIC), 4 output,
70 internal, 130/143 interrupted by SIGINT/SIGTERM (at any stage; the robot is stopped).
With --pioneer DEV the robot drives forward at --drive-cm-s once frames arrive and is stopped within
the frame that raises PANIC (it then stays stopped); it is also stopped on Ctrl-C, at the end of the
input and on any error.)";

}  // namespace

int main(int argc, char** argv) {
  mvnav::tools::ToolApp tool({"mvnav-cliff", kHelp, "setup file (TOML: key = value per flag, e.g. height-cm = 31)"});
  Options opt;
  add_flags(tool.app(), opt);
  return tool.run(argc, argv, [&] { return CliffRun(opt).run(); });
}
