// mvnav-cliff: live precipice detection. Camera / URL / file -> the library's live watch
// (mvnav::av::LiveCliffWatch over a CliffWatch: odometry step, PrecipiceDetector, stalls,
// the robot's stop), one CSV row per decision. Flags, wiring and the outputs: rows, status,
// the endings (input end, PANIC, loss, interrupt) and their summaries.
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

#include "mvnav/av/live_cliff_watch.hpp"
#include "mvnav/av/live_source.hpp"
#include "mvnav/cliff_watch.hpp"
#include "mvnav/error.hpp"
#include "mvnav/pioneer/robot_link.hpp"

#include <fmt/format.h>

#include <memory>
#include <optional>
#include <string>

namespace {

using Event = mvnav::av::LiveCliffEvent;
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
  explicit CliffRun(const Options& opt) : opt_(opt) {
    if (opt.odometry.method != "planar" && opt.odometry.method != "thesis")
      throw mvnav::ConfigError(fmt::format("--method {}: expected planar or thesis", opt.odometry.method));
    params_.method = opt.odometry.method == "planar" ? mvnav::OdometryMethod::kPlanar : mvnav::OdometryMethod::kThesis;
    params_.thesis = opt.odometry.to_params();
    params_.precipice = opt.precipice.to_params(opt.odometry.method);
    params_.thesis_debug = opt.pictures.any();
    opt.camera.validate();  // flag errors before anything is opened
    if (!opt.robot.enabled() && (opt.robot.drive_cm_s > 0.0 || !opt.robot.wheel_log.empty()))
      throw mvnav::ConfigError("--drive-cm-s and --wheel-log need --pioneer DEV");
    open();
  }

  int run();

 private:
  void open();
  /// A decision's wheel-log row, CSV row, status line and picture.
  void show(Event& e);
  /// The input was lost mid-run: the last row says PANIC, then the error (a non-zero exit).
  [[noreturn]] void on_lost(const std::exception_ptr& error);
  /// The CSV and the wheel log complete, then the summary.
  void commit_and_summarise();
  void summary() const;
  void print_pictures() const;
  int stop_at_panic(const mvnav::PrecipiceReport& r);
  int end_interrupted();
  int end_of_input();

  const Options& opt_;
  mvnav::CliffWatchParams params_;
  std::optional<mvnav::tools::CliffPictures> pictures_;
  std::unique_ptr<mvnav::tools::OutputFile> out_;
  std::unique_ptr<mvnav::av::LiveSource> live_;
  std::unique_ptr<mvnav::CliffWatch> watch_;
  std::unique_ptr<mvnav::tools::OutputFile> wheel_log_;
  std::optional<mvnav::pioneer::RobotLink> robot_;
  std::unique_ptr<mvnav::av::LiveCliffWatch> loop_;
  bool tty_ = false;
};

void CliffRun::open() {
  mvnav::av::LiveOptions lo = opt_.live.to_options();
  lo.copy_luma = opt_.pictures.any();
  lo.lossless_files = true;  // a file is analysed frame by frame; --realtime paces it like a camera
  pictures_.emplace(opt_.pictures, opt_.input);
  out_ = std::make_unique<mvnav::tools::OutputFile>(opt_.output);
  mvnav::tools::install_interrupt_handlers();
  lo.interrupt = mvnav::tools::interrupt_flag();
  live_ = std::make_unique<mvnav::av::LiveSource>(opt_.input, lo);
  mvnav::tools::print_live_setup("mvnav-cliff", *live_);
  // Vectors of a real lens or mount are analysed in the ideal camera (rectify.hpp).
  watch_ = std::make_unique<mvnav::CliffWatch>(opt_.camera.to_setup(live_->width_px(), live_->height_px()), params_);
  pictures_->start(*watch_, live_->frame_rate_hz());
  wheel_log_ = std::make_unique<mvnav::tools::OutputFile>(opt_.robot.wheel_log);
  if (wheel_log_->active()) wheel_log_->stream() << mvnav::pioneer::wheel_log_header() << '\n';
  const mvnav::tools::RobotFlags& rf = opt_.robot;
  if (rf.enabled()) {
    mvnav::pioneer::DriverOptions driver;
    driver.interrupt = mvnav::tools::interrupt_flag();
    robot_.emplace(rf.port, rf.baud, rf.to_params(), driver);
    fmt::print(stderr, "mvnav-cliff: robot {}{}\n", robot_->describe(),
               rf.drive_cm_s > 0.0 ? fmt::format(", driving forward at {} cm/s once frames arrive", rf.drive_cm_s)
                                   : std::string(", not driven (stopped on PANIC)"));
  }
  fmt::print(stderr, "mvnav-cliff: {} odometry, {} precipice detector{}\n", opt_.odometry.method,
             mvnav::to_string(params_.precipice.method),
             live_->lossless() ? "; the file is read frame by frame (no drops; --realtime paces it like a camera)" : "");
  out_->stream() << mvnav::cliff_csv_header() << '\n';
  tty_ = mvnav::tools::stderr_is_terminal();
  loop_ = std::make_unique<mvnav::av::LiveCliffWatch>(*live_, *watch_, robot_ ? &*robot_ : nullptr,
                                                      opt_.precipice.commanded_forward, mvnav::tools::interrupt_flag());
}

void CliffRun::show(Event& e) {
  const mvnav::PrecipiceReport& r = *e.report;
  mvnav::av::LiveFrame& frame = loop_->frame();
  if (e.emergency_stop)
    fmt::print(stderr, "mvnav-cliff: E_STOP sent (STOP could not brake in time from {:.0f} cm/s)\n",
               robot_->state().vel_m_s * 100.0);
  const bool stall = e.kind == Event::Kind::kStall;
  const std::string_view motion = stall ? "STALL" : mvnav::to_string(e.step->motion);
  const std::int64_t index = stall ? r.frame_index : frame.field.frame_index();
  if (!stall && wheel_log_->active() && robot_)
    wheel_log_->stream() << mvnav::pioneer::format_wheel_log_row(index, frame.field.time_s(),
                                                                 watch_->odometry().distance_m(),
                                                                 watch_->odometry().turn_rad(), robot_->state(),
                                                                 robot_->commanded_forward())
                         << '\n';
  out_->stream() << mvnav::format_cliff_row(index, stall ? r.time_s : frame.field.time_s(), motion, r, e.latency_ms)
                 << '\n';
  if (tty_)
    fmt::print(stderr, "\rframe {:6d} {:8} {:8} {:>15} {:6.1f} ms {:4d} dropped ", index, motion,
               mvnav::to_string(r.state), r.panic ? mvnav::to_string(r.reason) : std::string_view{}, e.latency_ms,
               frame.dropped_total);
  if (!stall) pictures_->offer(frame, *e.step, *watch_, r);  // never blocks
}

void CliffRun::summary() const {
  const mvnav::CliffWatchCounts& n = watch_->counts();
  const mvnav::av::LiveCliffStats st = loop_->stats();
  fmt::print(stderr, "{}mvnav-cliff: {} frames, {} PANIC{}, latency capture->decision median {:.1f} ms, p95 {:.1f} ms, "
             "max {:.1f} ms, {} dropped\n", tty_ && n.frames > 0 ? "\n" : "", n.frames, n.panics,
             n.first_panic_frame >= 0 ? fmt::format(" (first at frame {})", n.first_panic_frame) : "",
             st.latency_median_ms, st.latency_p95_ms, st.latency_max_ms, st.frames_dropped);
}

void CliffRun::commit_and_summarise() {
  out_->commit();
  if (wheel_log_->active()) wheel_log_->commit();
  summary();
}

void CliffRun::print_pictures() const {
  if (pictures_->active()) fmt::print(stderr, "mvnav-cliff: {}\n", pictures_->summary());
}

int CliffRun::stop_at_panic(const mvnav::PrecipiceReport& r) {
  live_->stop();
  commit_and_summarise();
  pictures_->finish_quietly();
  print_pictures();
  fmt::print(stderr, "mvnav-cliff: PANIC at frame {} ({:.3f} s, {}): stopping (exit {})\n", r.frame_index, r.time_s,
             mvnav::to_string(r.reason), kExitPanic);
  return kExitPanic;
}

void CliffRun::on_lost(const std::exception_ptr& error) {
  const std::int64_t frames = watch_->counts().frames;
  const mvnav::av::LiveFrame& f = loop_->frame();
  const auto& last = watch_->last_report();
  out_->stream() << fmt::format("{},{:.6f},LOST,{:d},{:d},1,PANIC,input lost,{:.3f}\n",
                                frames > 0 ? f.field.frame_index() + 1 : 0, frames > 0 ? f.field.time_s() : 0.0,
                                last.watching, last.warning, frames > 0 ? f.latency_ms() : 0.0);
  // Both logs keep what they had, marked, like any output of a run that ended early.
  out_->commit_incomplete("the input was lost mid-run");
  wheel_log_->commit_incomplete("the input was lost mid-run");
  summary();
  pictures_->finish_quietly();
  print_pictures();
  fmt::print(stderr, "mvnav-cliff: PANIC: the input was lost mid-run\n");
  std::rethrow_exception(error);
}

int CliffRun::end_interrupted() {
  if (robot_) robot_->stop();  // first, before any output is finished
  live_->stop();
  commit_and_summarise();
  pictures_->finish_quietly();
  fmt::print(stderr, "mvnav-cliff: interrupted ({}){} (exit {})\n", mvnav::tools::interrupt_signal_name(),
             robot_ ? ": robot stopped" : "", mvnav::tools::interrupted_exit_code());
  return mvnav::tools::interrupted_exit_code();
}

int CliffRun::end_of_input() {
  commit_and_summarise();
  if (watch_->counts().frames == 0) throw mvnav::FormatError(fmt::format("'{}' delivered no frames", opt_.input));
  pictures_->finish();  // throws when a picture could not be written or a snapshot frame was missing
  print_pictures();
  return mvnav::tools::kExitOk;
}

int CliffRun::run() {
  for (Event e = loop_->next(); e.kind != Event::Kind::kEnd; e = loop_->next()) {
    if (e.kind == Event::Kind::kLost) on_lost(e.error);
    show(e);
    if (opt_.stop_on_panic && (e.kind == Event::Kind::kStall || e.report->panic)) return stop_at_panic(*e.report);
  }
  return mvnav::tools::interrupted() ? end_interrupted() : end_of_input();
}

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
