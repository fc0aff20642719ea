// mvnav-cliff: live precipice detection. Camera / URL / file -> motion fields
// (mvnav::av::LiveSource) -> odometry step (planar by default, or the thesis classifier) ->
// PrecipiceDetector, one CSV row per frame. Parsing and wiring only: CliffRun's named steps
// are open, estimate, decide, write a row, and the endings (input end, PANIC, stall, loss,
// interrupt).
#include "camera_options.hpp"
#include "cli_common.hpp"
#include "cliff_pictures.hpp"
#include "field_input.hpp"
#include "interrupt.hpp"
#include "live_options.hpp"
#include "odometry_options.hpp"
#include "precipice_options.hpp"
#include "robot_link.hpp"
#include "setup_file.hpp"

#include "mvnav/av/ffmpeg_log.hpp"
#include "mvnav/av/live_source.hpp"
#include "mvnav/error.hpp"
#include "mvnav/planar.hpp"
#include "mvnav/precipice.hpp"
#include "mvnav/version.hpp"
#include "mvnav/vodometry.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

namespace {

constexpr int kExitPanic = 10;  ///< --stop-on-panic: stopped at the first PANIC
constexpr const char* kCsvHeader = "frame,time_s,motion,watching,warning,panic,state,reason,latency_ms";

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

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  const auto k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5);
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

using LiveClock = mvnav::av::LiveClock;

/// One run of mvnav-cliff, from the opened input to its exit code.
class CliffRun {
 public:
  explicit CliffRun(const Options& opt) : opt_(opt) {
    if (opt.odometry.method != "planar" && opt.odometry.method != "thesis")
      throw mvnav::ConfigError(fmt::format("--method {}: expected planar or thesis", opt.odometry.method));
    vparams_ = opt.odometry.to_params();
    pparams_ = opt.precipice.to_params(opt.odometry.method);
    opt.camera.validate();  // flag errors before anything is opened
    if (!opt.robot.enabled() && (opt.robot.drive_cm_s > 0.0 || !opt.robot.wheel_log.empty()))
      throw mvnav::ConfigError("--drive-cm-s and --wheel-log need --pioneer DEV");
    open();
  }

  int run();

 private:
  void open();
  [[nodiscard]] mvnav::PrecipiceContext context() const;
  /// The frame's odometry step, the one type both methods give the detector.
  [[nodiscard]] mvnav::OdometryStep estimate(const mvnav::MotionField& field);
  /// Robot stop and counters of a decision (a frame's or a stall's).
  void decided(const mvnav::PrecipiceReport& r);
  void write_row(std::int64_t frame, double time_s, std::string_view motion, const mvnav::PrecipiceReport& r,
                 double latency_ms);
  void show_status(std::int64_t frame, std::string_view motion, const mvnav::PrecipiceReport& r, double latency_ms,
                   std::int64_t dropped);
  /// No frame by the wake time: the fail-safe PANIC while a stall lasts. Exit code if stopping.
  std::optional<int> on_timeout();
  /// One delivered frame. Exit code if stopping.
  std::optional<int> on_frame();
  [[noreturn]] void on_lost();
  void summary() const;
  int stop_at_panic(const mvnav::PrecipiceReport& r);
  int end_interrupted();
  int end_of_input();

  const Options& opt_;
  mvnav::VOdometryParams vparams_;
  mvnav::PrecipiceParams pparams_;
  bool planar_ = true;
  std::unique_ptr<mvnav::tools::CliffPictures> pictures_;
  std::unique_ptr<mvnav::tools::OutputFile> out_;
  std::unique_ptr<mvnav::av::LiveSource> live_;
  std::unique_ptr<mvnav::FieldRectifier> rectifier_;
  std::unique_ptr<mvnav::VOdometryEstimator> vo_;
  mvnav::PlanarEstimator planar_estimator_;
  std::unique_ptr<mvnav::PrecipiceDetector> detector_;
  std::unique_ptr<mvnav::VOdometry> visual_;  // accumulated visual odometry (--wheel-log, pictures)
  std::unique_ptr<mvnav::tools::OutputFile> wheel_log_;
  std::optional<mvnav::tools::RobotLink> robot_;
  mvnav::StepDebug debug_;  // the thesis vectors' votes, for the pictures
  double near_view_m_ = 0.0;  // nearest floor in view (camera foot point to the bottom row)
  bool tty_ = false;
  /// A file read frame by frame (LiveSource::lossless()): no frame ages, no stall timer.
  bool lossless_ = false;
  LiveClock::duration period_{};
  LiveClock::time_point wake_ = LiveClock::time_point::max();
  mvnav::av::LiveFrame frame_;
  std::vector<double> latencies_;
  std::int64_t frames_ = 0, panics_ = 0, first_panic_ = -1;
};

void CliffRun::open() {
  mvnav::av::LiveOptions lo = opt_.live.to_options();
  lo.copy_luma = opt_.pictures.any();
  lo.lossless_files = true;  // a file is analysed frame by frame; --realtime paces it like a camera
  pictures_ = std::make_unique<mvnav::tools::CliffPictures>(opt_.pictures, opt_.input);
  out_ = std::make_unique<mvnav::tools::OutputFile>(opt_.output);
  mvnav::tools::install_interrupt_handlers();
  lo.interrupt = mvnav::tools::interrupt_flag();
  live_ = std::make_unique<mvnav::av::LiveSource>(opt_.input, lo);
  mvnav::tools::print_live_setup("mvnav-cliff", *live_);
  lossless_ = live_->lossless();
  planar_ = opt_.odometry.method == "planar";
  // Vectors of a real lens or mount are analysed in the ideal camera (rectify.hpp).
  rectifier_ = std::make_unique<mvnav::FieldRectifier>(opt_.camera.to_setup(live_->width_px(), live_->height_px()));
  if (!rectifier_->is_identity()) {
    mvnav::PlanarParams pp = planar_estimator_.params();
    pp.exact_positions = true;
    planar_estimator_ = mvnav::PlanarEstimator(pp);
  }
  vo_ = std::make_unique<mvnav::VOdometryEstimator>(rectifier_->ideal_setup(), vparams_);
  detector_ = std::make_unique<mvnav::PrecipiceDetector>(vo_->lut(), pparams_);
  near_view_m_ = vo_->lut().geometry().bottom_distance_m;
  visual_ = std::make_unique<mvnav::VOdometry>(vo_->lut().setup(), vparams_);
  pictures_->start(vo_->lut().setup(), detector_->layout(),
                   planar_ ? planar_estimator_.params().eval_top_fraction : vparams_.eval_top_fraction,
                   live_->frame_rate_hz());
  wheel_log_ = std::make_unique<mvnav::tools::OutputFile>(opt_.robot.wheel_log);
  if (wheel_log_->active()) mvnav::tools::write_wheel_log_header(wheel_log_->stream());
  if (opt_.robot.enabled()) {
    robot_.emplace(opt_.robot, mvnav::tools::interrupt_flag());
    fmt::print(stderr, "mvnav-cliff: robot {}{}\n", robot_->describe(),
               opt_.robot.drive_cm_s > 0.0 ? fmt::format(", driving forward at {} cm/s once frames arrive",
                                                         opt_.robot.drive_cm_s)
                                           : std::string(", not driven (stopped on PANIC)"));
  }
  fmt::print(stderr, "mvnav-cliff: {} odometry, {} precipice detector{}\n", opt_.odometry.method,
             mvnav::to_string(pparams_.method),
             lossless_ ? "; the file is read frame by frame (no drops; --realtime paces it like a camera)" : "");
  out_->stream() << kCsvHeader << '\n';
  tty_ = mvnav::tools::stderr_is_terminal();
  period_ = std::chrono::duration_cast<LiveClock::duration>(std::chrono::duration<double>(1.0 / live_->frame_rate_hz()));
}

mvnav::PrecipiceContext CliffRun::context() const {
  mvnav::PrecipiceContext ctx;
  ctx.commanded_forward = opt_.precipice.commanded_forward || (robot_ && robot_->commanded_forward());
  ctx.frame_period_s = 1.0 / live_->frame_rate_hz();
  return ctx;
}

mvnav::OdometryStep CliffRun::estimate(const mvnav::MotionField& field) {
  if (planar_) return mvnav::to_odometry_step(planar_estimator_.estimate(field, vo_->lut()));
  return vo_->estimate(field, pictures_->active() ? &debug_ : nullptr);
}

void CliffRun::decided(const mvnav::PrecipiceReport& r) {
  if (robot_ && r.panic && robot_->panic_stop(near_view_m_))  // within the frame that raised PANIC
    fmt::print(stderr, "mvnav-cliff: E_STOP sent (STOP could not brake in time from {:.0f} cm/s)\n",
               robot_->state().vel_m_s * 100.0);
  if (r.panic) {
    ++panics_;
    if (first_panic_ < 0) first_panic_ = r.frame_index;
  }
}

void CliffRun::write_row(std::int64_t frame, double time_s, std::string_view motion, const mvnav::PrecipiceReport& r,
                         double latency_ms) {
  out_->stream() << fmt::format("{},{:.6f},{},{:d},{:d},{:d},{},{},{:.3f}\n", frame, time_s, motion, r.watching,
                                r.warning, r.panic, mvnav::to_string(r.state), mvnav::to_string(r.reason), latency_ms);
}

void CliffRun::show_status(std::int64_t frame, std::string_view motion, const mvnav::PrecipiceReport& r,
                           double latency_ms, std::int64_t dropped) {
  if (!tty_) return;
  fmt::print(stderr, "\rframe {:6d} {:8} {:8} {:>15} {:6.1f} ms {:4d} dropped ", frame, motion,
             mvnav::to_string(r.state), r.panic ? mvnav::to_string(r.reason) : std::string_view{}, latency_ms, dropped);
}

void CliffRun::summary() const {
  const auto st = live_->stats();
  fmt::print(stderr, "{}mvnav-cliff: {} frames, {} PANIC{}, latency capture->decision median {:.1f} ms, p95 {:.1f} ms, "
             "max {:.1f} ms, {} dropped\n", tty_ && frames_ > 0 ? "\n" : "", frames_, panics_,
             first_panic_ >= 0 ? fmt::format(" (first at frame {})", first_panic_) : "", percentile(latencies_, 0.5),
             percentile(latencies_, 0.95), percentile(latencies_, 1.0), st.frames_dropped);
}

int CliffRun::stop_at_panic(const mvnav::PrecipiceReport& r) {
  live_->stop();
  out_->commit();
  if (wheel_log_->active()) wheel_log_->commit();
  summary();
  pictures_->finish_quietly();
  if (pictures_->active()) fmt::print(stderr, "mvnav-cliff: {}\n", pictures_->summary());
  fmt::print(stderr, "mvnav-cliff: PANIC at frame {} ({:.3f} s, {}): stopping (exit {})\n", r.frame_index, r.time_s,
             mvnav::to_string(r.reason), kExitPanic);
  return kExitPanic;
}

void CliffRun::on_lost() {
  // Lost mid-run: stop the robot, the last row says PANIC, then the error and a non-zero exit.
  if (robot_) robot_->panic_stop(near_view_m_);
  const auto& last = detector_->last_report();
  out_->stream() << fmt::format("{},{:.6f},LOST,{:d},{:d},1,PANIC,input lost,{:.3f}\n",
                                frames_ > 0 ? frame_.field.frame_index() + 1 : 0, frames_ > 0 ? frame_.field.time_s() : 0.0,
                                last.watching, last.warning, frames_ > 0 ? frame_.latency_ms() : 0.0);
  // Both logs keep what they had, marked, like any output of a run that ended early.
  out_->commit_incomplete("the input was lost mid-run");
  wheel_log_->commit_incomplete("the input was lost mid-run");
  summary();
  pictures_->finish_quietly();
  if (pictures_->active()) fmt::print(stderr, "mvnav-cliff: {}\n", pictures_->summary());
  fmt::print(stderr, "mvnav-cliff: PANIC: the input was lost mid-run\n");
  throw;  // rethrows the error being handled (called from a catch block)
}

std::optional<int> CliffRun::on_timeout() {
  // No frame for too long: judged now, on the frames' clock, not when the next one comes.
  const auto now = LiveClock::now();
  wake_ = now + period_;
  if (robot_) robot_->service();
  const double now_s = frame_.field.time_s() + std::chrono::duration<double>(now - frame_.captured).count();
  const auto r = detector_->overdue(now_s, context());
  if (!r) return std::nullopt;
  decided(*r);
  write_row(r->frame_index, r->time_s, "STALL", *r, frame_.latency_ms(now));
  show_status(r->frame_index, "STALL", *r, frame_.latency_ms(now), frame_.dropped_total);
  if (opt_.stop_on_panic) return stop_at_panic(*r);
  return std::nullopt;
}

std::optional<int> CliffRun::on_frame() {
  const mvnav::MotionField& field = rectifier_->apply(frame_.field);
  const mvnav::OdometryStep step = estimate(field);
  if (robot_) robot_->service();  // keep-alive, wheel odometry; throws if the link is lost
  mvnav::PrecipiceContext ctx = context();
  // A file read frame by frame has no capture clock: its frames' ages say nothing.
  ctx.frame_age_s = lossless_ ? std::numeric_limits<double>::quiet_NaN() : frame_.latency_ms() / 1000.0;
  const mvnav::PrecipiceReport& r = detector_->update(field, step, ctx);
  decided(r);
  if (robot_ && frames_ == 0 && r.state != mvnav::CliffState::kPanic) robot_->start_driving();
  const double latency_ms = frame_.latency_ms();  // capture -> decision
  latencies_.push_back(latency_ms);
  ++frames_;
  const double due_s = detector_->overdue_at_s(context());
  wake_ = !lossless_ && std::isfinite(due_s)
              ? frame_.captured + std::chrono::duration_cast<LiveClock::duration>(
                                      std::chrono::duration<double>(due_s - frame_.field.time_s() + 1e-3))
              : LiveClock::time_point::max();
  visual_->apply(step);
  if (wheel_log_->active() && robot_)
    mvnav::tools::write_wheel_log_row(wheel_log_->stream(), frame_.field.frame_index(), frame_.field.time_s(),
                                      visual_->distance_m(), visual_->turn_rad(), robot_->state(),
                                      robot_->commanded_forward());
  write_row(frame_.field.frame_index(), frame_.field.time_s(), mvnav::to_string(step.motion), r, latency_ms);
  show_status(frame_.field.frame_index(), mvnav::to_string(step.motion), r, latency_ms, frame_.dropped_total);
  pictures_->offer(frame_, step, planar_ ? nullptr : &debug_.classification, r, *visual_);  // never blocks
  if (r.panic && opt_.stop_on_panic) return stop_at_panic(r);
  return std::nullopt;
}

int CliffRun::end_interrupted() {
  if (robot_) robot_->stop();  // first, before any output is finished
  live_->stop();
  out_->commit();
  if (wheel_log_->active()) wheel_log_->commit();
  summary();
  pictures_->finish_quietly();
  fmt::print(stderr, "mvnav-cliff: interrupted ({}){} (exit {})\n", mvnav::tools::interrupt_signal_name(),
             robot_ ? ": robot stopped" : "", mvnav::tools::interrupted_exit_code());
  return mvnav::tools::interrupted_exit_code();
}

int CliffRun::end_of_input() {
  out_->commit();
  if (wheel_log_->active()) wheel_log_->commit();
  summary();
  if (frames_ == 0) throw mvnav::FormatError(fmt::format("'{}' delivered no frames", opt_.input));
  pictures_->finish();  // throws when a picture could not be written or a snapshot frame was missing
  if (pictures_->active()) fmt::print(stderr, "mvnav-cliff: {}\n", pictures_->summary());
  return mvnav::tools::kExitOk;
}

int CliffRun::run() {
  while (!mvnav::tools::interrupted()) {
    mvnav::av::LiveSource::Next got{};
    try {
      // Wake up when the next frame's absence becomes danger (fail-safe PANIC while a stall lasts).
      got = live_->next_until(frame_, wake_);
    } catch (const mvnav::Error&) {
      on_lost();
    }
    if (got == mvnav::av::LiveSource::Next::kEnd) break;
    const auto code = got == mvnav::av::LiveSource::Next::kTimeout ? on_timeout() : on_frame();
    if (code) return *code;
  }
  return mvnav::tools::interrupted() ? end_interrupted() : end_of_input();
}

}  // namespace

int main(int argc, char** argv) {
  mvnav::av::set_ffmpeg_log_quiet(true);
  CLI::App app{"mvnav-cliff: live precipice (floor edge) detection from encoder motion vectors.\n"
               "INPUT is a V4L2 camera (/dev/videoN), any FFmpeg URL, or a video file. A file is analysed frame by\n"
               "frame, as fast as the machine allows, the same rows on every run (--realtime paces it like a camera,\n"
               "dropping the oldest frame when behind, as for a camera). Raw camera frames are re-encoded for their\n"
               "vectors; H.264 is decoded directly. Odometry: --method planar (default; the detector judges every\n"
               "patch against the floor motion the (v, w) estimate predicts, on any path with a forward component)\n"
               "or --method thesis (the thesis' classifier and detector: FORWARD frames only).\n"
               "Per-frame CSV on stdout or -o: " + std::string(kCsvHeader) + "\n"
               "(state CLEAR/WATCHING/WARNING/PANIC; reason none, edge, too few vectors, stale frame, frame gap, no\n"
               "data, motion mismatch, view lost, input lost; latency = frame capture -> decision, ms). While moving,\n"
               "no frame for more than --max-frame-gap-frames frame periods is PANIC at once: a row with motion STALL\n"
               "(frame = the last one's, time_s = now on the frames' clock) per frame period while the stall lasts.\n"
               "FIFOs, pipes and raw devices are stamped on arrival. A one-line live status on stderr when it is a\n"
               "terminal. Same setup file and camera/odometry flags as mvnav-odom.\n"
               "Exit codes: 0 the input ended (no --stop-on-panic, or no PANIC), 10 --stop-on-panic stopped at the\n"
               "first PANIC, 2 usage, 3 input: missing/busy camera, unsupported format, nothing from a FIFO within\n"
               "--open-timeout-s, or the input lost mid-run (its last CSV row is motion LOST, state PANIC), 4 output,\n"
               "70 internal, 130/143 interrupted by SIGINT/SIGTERM (at any stage; the robot is stopped).\n"
               "With --pioneer DEV the robot drives forward at --drive-cm-s once frames arrive and is stopped within\n"
               "the frame that raises PANIC (it then stays stopped); it is also stopped on Ctrl-C, at the end of the\n"
               "input and on any error.",
               "mvnav-cliff"};
  app.set_version_flag("--version", MVNAV_VERSION_STRING);
  mvnav::tools::add_config_flag(app, "setup file (TOML: key = value per flag, e.g. height-cm = 31)");
  Options opt;
  app.add_option("INPUT", opt.input, "camera device (/dev/video0), FFmpeg URL, or video file")->required();
  app.add_option("-o,--output", opt.output, "per-frame CSV file ('-' = stdout)")->capture_default_str();
  app.add_flag("--stop-on-panic", opt.stop_on_panic, "exit with code 10 at the first PANIC (after writing its row)");
  mvnav::tools::add_camera_flags(app, opt.camera);
  mvnav::tools::add_odometry_flags(app, opt.odometry);
  mvnav::tools::add_precipice_flags(app, opt.precipice);
  mvnav::tools::add_live_flags(app, opt.live);
  mvnav::tools::add_robot_flags(app, opt.robot);
  mvnav::tools::add_cliff_picture_flags(app, opt.pictures);
  return mvnav::tools::run_tool(app, argc, argv, [&] { return CliffRun(opt).run(); });
}
