// mvnav-cliff: live precipice detection. Camera / URL / file -> motion fields
// (mvnav::av::LiveSource) -> odometry class (VOdometryEstimator) -> PrecipiceDetector,
// one CSV row per frame. Parsing and wiring only.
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
#include "mvnav/precipice.hpp"
#include "mvnav/version.hpp"
#include "mvnav/vodometry.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <vector>

namespace {

constexpr int kExitPanic = 10;  ///< --stop-on-panic: stopped at the first PANIC

struct Options {
  std::string input;
  std::string output = "-";
  bool stop_on_panic = false;
  mvnav::tools::CameraFlags camera;
  /// The precipice detector judges the thesis classifier's FORWARD frames: thesis by default
  /// here (mvnav-odom's default is planar).
  mvnav::tools::OdometryFlags odometry{.method = "thesis"};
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

int run(const Options& opt) {
  if (opt.odometry.method != "thesis")
    throw mvnav::ConfigError(fmt::format("--method {}: mvnav-cliff needs the thesis classifier (it judges FORWARD "
                                         "frames); use --method thesis", opt.odometry.method));
  const mvnav::VOdometryParams vparams = opt.odometry.to_params();
  const mvnav::PrecipiceParams pparams = opt.precipice.to_params();
  (void)opt.camera.to_setup(320, 240);  // flag errors before anything is opened
  if (!opt.robot.enabled() && (opt.robot.drive_cm_s > 0.0 || !opt.robot.wheel_log.empty()))
    throw mvnav::ConfigError("--drive-cm-s and --wheel-log need --pioneer DEV");
  mvnav::av::LiveOptions lo = opt.live.to_options();
  lo.copy_luma = opt.pictures.any();
  mvnav::tools::CliffPictures pictures(opt.pictures, opt.input);
  mvnav::tools::OutputFile out(opt.output);
  mvnav::tools::install_interrupt_handlers();
  lo.interrupt = mvnav::tools::interrupt_flag();
  mvnav::av::LiveSource live(opt.input, lo);
  mvnav::tools::print_live_setup("mvnav-cliff", live);
  mvnav::VOdometryEstimator vo(opt.camera.to_setup(live.width_px(), live.height_px()), vparams);
  mvnav::PrecipiceDetector detector(vo.lut(), pparams);
  const double near_view_m = vo.lut().geometry().bottom_distance_m;  // nearest floor in view (camera foot point)
  mvnav::VOdometry visual(vo.lut().setup(), vparams);  // accumulated visual odometry (--wheel-log)
  mvnav::StepDebug debug;  // the vectors' votes, for the pictures
  pictures.start(vo.lut().setup(), detector.layout(), vparams.eval_top_fraction, live.frame_rate_hz());
  mvnav::tools::OutputFile wheel_log(opt.robot.wheel_log);
  if (wheel_log.active()) mvnav::tools::write_wheel_log_header(wheel_log.stream());
  std::optional<mvnav::tools::RobotLink> robot;
  if (opt.robot.enabled()) {
    robot.emplace(opt.robot, mvnav::tools::interrupt_flag());
    fmt::print(stderr, "mvnav-cliff: robot {}{}\n", robot->describe(),
               opt.robot.drive_cm_s > 0.0 ? fmt::format(", driving forward at {} cm/s once frames arrive",
                                                        opt.robot.drive_cm_s)
                                          : std::string(", not driven (stopped on PANIC)"));
  }
  std::ostream& os = out.stream();
  os << "frame,time_s,motion,watching,warning,panic,state,latency_ms\n";
  const bool tty = mvnav::tools::stderr_is_terminal();
  std::vector<double> latencies;
  std::int64_t frames = 0, panics = 0, first_panic = -1;
  mvnav::av::LiveFrame frame;
  const auto summary = [&] {
    const auto st = live.stats();
    fmt::print(stderr, "{}mvnav-cliff: {} frames, {} PANIC{}, latency capture->decision median {:.1f} ms, p95 {:.1f} ms, "
               "max {:.1f} ms, {} dropped\n", tty && frames > 0 ? "\n" : "", frames, panics,
               first_panic >= 0 ? fmt::format(" (first at frame {})", first_panic) : "", percentile(latencies, 0.5),
               percentile(latencies, 0.95), percentile(latencies, 1.0), st.frames_dropped);
  };
  const auto context = [&] {
    mvnav::PrecipiceContext ctx;
    ctx.commanded_forward = opt.precipice.commanded_forward || (robot && robot->commanded_forward());
    ctx.frame_period_s = 1.0 / live.frame_rate_hz();
    return ctx;
  };
  // Robot stop and counters of a decision (a frame's or a stall's).
  const auto decided = [&](const mvnav::PrecipiceReport& r) {
    if (robot && r.panic && robot->panic_stop(near_view_m))  // within the frame that raised PANIC
      fmt::print(stderr, "mvnav-cliff: E_STOP sent (STOP could not brake in time from {:.0f} cm/s)\n",
                 robot->state().vel_m_s * 100.0);
    if (r.panic) {
      ++panics;
      if (first_panic < 0) first_panic = r.frame_index;
    }
  };
  const auto stop_at_panic = [&](const mvnav::PrecipiceReport& r) {
    live.stop();
    out.commit();
    if (wheel_log.active()) wheel_log.commit();
    summary();
    pictures.finish_quietly();
    if (pictures.active()) fmt::print(stderr, "mvnav-cliff: {}\n", pictures.summary());
    fmt::print(stderr, "mvnav-cliff: PANIC at frame {} ({:.3f} s, {}): stopping (exit {})\n", r.frame_index, r.time_s,
               mvnav::to_string(r.reason), kExitPanic);
    return kExitPanic;
  };
  using LiveClock = mvnav::av::LiveClock;
  const auto period = std::chrono::duration_cast<LiveClock::duration>(std::chrono::duration<double>(1.0 / live.frame_rate_hz()));
  // Wake up when the next frame's absence becomes danger (fail-safe PANIC while a stall lasts).
  LiveClock::time_point wake = LiveClock::time_point::max();
  while (!mvnav::tools::interrupted()) {
    mvnav::av::LiveSource::Next got{};
    try {
      got = live.next_until(frame, wake);
    } catch (const mvnav::Error&) {
      // Lost mid-run: stop the robot, the last row says PANIC, then the error and a non-zero exit.
      if (robot) robot->panic_stop(near_view_m);
      const auto& last = detector.last_report();
      os << fmt::format("{},{:.6f},LOST,{:d},{:d},1,PANIC,{:.3f}\n", frames > 0 ? frame.field.frame_index() + 1 : 0,
                        frames > 0 ? frame.field.time_s() : 0.0, last.watching, last.warning,
                        frames > 0 ? frame.latency_ms() : 0.0);
      // Both logs keep what they had, marked, like any output of a run that ended early.
      out.commit_incomplete("the input was lost mid-run");
      wheel_log.commit_incomplete("the input was lost mid-run");
      summary();
      pictures.finish_quietly();
      if (pictures.active()) fmt::print(stderr, "mvnav-cliff: {}\n", pictures.summary());
      fmt::print(stderr, "mvnav-cliff: PANIC: the input was lost mid-run\n");
      throw;
    }
    if (got == mvnav::av::LiveSource::Next::kEnd) break;
    if (got == mvnav::av::LiveSource::Next::kTimeout) {
      // No frame for too long: judged now, on the frames' clock, not when the next one comes.
      const auto now = LiveClock::now();
      wake = now + period;
      if (robot) robot->service();
      const double now_s = frame.field.time_s() + std::chrono::duration<double>(now - frame.captured).count();
      const auto r = detector.overdue(now_s, context());
      if (!r) continue;
      decided(*r);
      os << fmt::format("{},{:.6f},STALL,{:d},{:d},1,PANIC,{:.3f}\n", r->frame_index, r->time_s, r->watching,
                        r->warning, frame.latency_ms(now));
      if (tty)
        fmt::print(stderr, "\rframe {:6d} {:8} {:8} {:>15} {:6.1f} ms {:4d} dropped ", r->frame_index, "STALL", "PANIC",
                   mvnav::to_string(r->reason), frame.latency_ms(now), frame.dropped_total);
      if (opt.stop_on_panic) return stop_at_panic(*r);
      continue;
    }
    const mvnav::OdometryStep step = vo.estimate(frame.field, pictures.active() ? &debug : nullptr);
    if (robot) robot->service();  // keep-alive, wheel odometry; throws if the link is lost
    mvnav::PrecipiceContext ctx = context();
    ctx.frame_age_s = frame.latency_ms() / 1000.0;
    const mvnav::PrecipiceReport& r = detector.update(frame.field, step, ctx);
    decided(r);
    if (robot && frames == 0 && r.state != mvnav::CliffState::kPanic) robot->start_driving();
    const double latency_ms = frame.latency_ms();  // capture -> decision
    latencies.push_back(latency_ms);
    ++frames;
    const double due_s = detector.overdue_at_s(context());
    wake = std::isfinite(due_s) ? frame.captured + std::chrono::duration_cast<LiveClock::duration>(
                                                       std::chrono::duration<double>(due_s - frame.field.time_s() + 1e-3))
                                : LiveClock::time_point::max();
    visual.apply(step);
    if (wheel_log.active() && robot)
      mvnav::tools::write_wheel_log_row(wheel_log.stream(), frame.field.frame_index(), frame.field.time_s(),
                                        visual.distance_m(), visual.turn_rad(), robot->state(), robot->commanded_forward());
    os << fmt::format("{},{:.6f},{},{:d},{:d},{:d},{},{:.3f}\n", frame.field.frame_index(), frame.field.time_s(),
                      mvnav::to_string(step.motion), r.watching, r.warning, r.panic, mvnav::to_string(r.state),
                      latency_ms);
    if (tty)
      fmt::print(stderr, "\rframe {:6d} {:8} {:8} {:>15} {:6.1f} ms {:4d} dropped ", frame.field.frame_index(),
                 mvnav::to_string(step.motion), mvnav::to_string(r.state),
                 r.panic ? mvnav::to_string(r.reason) : std::string_view{}, latency_ms, frame.dropped_total);
    pictures.offer(frame, step, &debug.classification, r, visual);  // after the decision; never blocks
    if (r.panic && opt.stop_on_panic) return stop_at_panic(r);
  }
  if (mvnav::tools::interrupted()) {
    if (robot) robot->stop();  // first, before any output is finished
    live.stop();
    out.commit();
    if (wheel_log.active()) wheel_log.commit();
    summary();
    pictures.finish_quietly();
    fmt::print(stderr, "mvnav-cliff: interrupted ({}){} (exit {})\n", mvnav::tools::interrupt_signal_name(),
               robot ? ": robot stopped" : "", mvnav::tools::interrupted_exit_code());
    return mvnav::tools::interrupted_exit_code();
  }
  out.commit();
  if (wheel_log.active()) wheel_log.commit();
  summary();
  if (frames == 0) throw mvnav::FormatError(fmt::format("'{}' delivered no frames", opt.input));
  pictures.finish();  // throws when a picture could not be written or a snapshot frame was missing
  if (pictures.active()) fmt::print(stderr, "mvnav-cliff: {}\n", pictures.summary());
  return mvnav::tools::kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  mvnav::av::set_ffmpeg_log_quiet(true);
  CLI::App app{"mvnav-cliff: live precipice (floor edge) detection from encoder motion vectors.\n"
               "INPUT is a V4L2 camera (/dev/videoN), any FFmpeg URL, or a video file (--realtime paces it like a\n"
               "camera). Raw camera frames are re-encoded for their vectors; H.264 is decoded directly.\n"
               "Per-frame CSV on stdout or -o: frame,time_s,motion,watching,warning,panic,state,latency_ms\n"
               "(state CLEAR/WATCHING/WARNING/PANIC; latency = frame capture -> decision, ms). While moving, no frame\n"
               "for more than --max-frame-gap-frames frame periods is PANIC at once: a row with motion STALL (frame =\n"
               "the last one's, time_s = now on the frames' clock) per frame period while the stall lasts. FIFOs,\n"
               "pipes and raw devices are stamped on arrival. A one-line live status on stderr when it is a terminal.\n"
               "Same setup file and camera/odometry flags as mvnav-odom.\n"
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
  return mvnav::tools::run_tool(app, argc, argv, [&] { return run(opt); });
}
